# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -14.328863
- -29.340704
- -24.789192
- -14.215399
seeds:
- 10000
- 10001
- 10002
- 10003
