# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -38.513971
- -0.020573
- -0.31116
- 6.20346
seeds:
- 10000
- 10001
- 10002
- 10003
