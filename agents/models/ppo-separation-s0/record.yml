# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -39.596271
- 2.723754
- -6.52365
- -6.435608
seeds:
- 10000
- 10001
- 10002
- 10003
