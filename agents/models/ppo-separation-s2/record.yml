# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -64.615551
- -81.27935
- 1.744793
- -16.753413
seeds:
- 10000
- 10001
- 10002
- 10003
