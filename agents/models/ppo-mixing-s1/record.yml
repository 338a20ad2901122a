# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -32.920921
- -39.629126
- -54.526045
- -38.13221
seeds:
- 10000
- 10001
- 10002
- 10003
