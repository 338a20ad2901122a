# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -2.341326
- -3.491841
- -1.319689
- -4.404212
seeds:
- 10000
- 10001
- 10002
- 10003
