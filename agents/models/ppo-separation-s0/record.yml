# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -7.551758
- -5.561332
- -12.590707
- -12.562004
seeds:
- 10000
- 10001
- 10002
- 10003
