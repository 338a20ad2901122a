# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -10.42157
- -12.618619
- -17.537366
- -18.576111
seeds:
- 10000
- 10001
- 10002
- 10003
