# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -57.220063
- -57.785086
- -44.932035
- -49.629833
seeds:
- 10000
- 10001
- 10002
- 10003
