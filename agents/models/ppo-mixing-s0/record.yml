# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -35.004953
- -24.574803
- -14.380672
- -36.780889
seeds:
- 10000
- 10001
- 10002
- 10003
