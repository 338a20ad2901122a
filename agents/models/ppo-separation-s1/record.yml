# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -4.155231
- 4.164336
- 0.901065
- -2.975458
seeds:
- 10000
- 10001
- 10002
- 10003
