# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- 1.799822
- -5.580834
- -1.31496
- -43.840814
seeds:
- 10000
- 10001
- 10002
- 10003
