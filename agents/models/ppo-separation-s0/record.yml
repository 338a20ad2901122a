# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -3.084755
- 5.216295
- -3.215406
- 2.235732
seeds:
- 10000
- 10001
- 10002
- 10003
