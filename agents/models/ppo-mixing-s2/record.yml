# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -17.162887
- -27.068199
- -25.424259
- -18.806282
seeds:
- 10000
- 10001
- 10002
- 10003
