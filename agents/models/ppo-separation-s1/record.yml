# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -28.33573
- 2.710843
- -9.630523
- 3.87042
seeds:
- 10000
- 10001
- 10002
- 10003
