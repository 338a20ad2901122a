# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -45.180364
- -32.780118
- -46.600933
- -49.947543
seeds:
- 10000
- 10001
- 10002
- 10003
