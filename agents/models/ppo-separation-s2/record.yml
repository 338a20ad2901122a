# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- 2.050657
- -54.097125
- 1.881747
- -8.245058
seeds:
- 10000
- 10001
- 10002
- 10003
