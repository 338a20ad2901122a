# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- 1.79704
- 1.678246
- -4.43904
- -8.588336
seeds:
- 10000
- 10001
- 10002
- 10003
