# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -42.408622
- -43.95148
- -38.802239
- -33.899653
seeds:
- 10000
- 10001
- 10002
- 10003
