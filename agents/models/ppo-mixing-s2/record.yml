# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -23.519397
- -10.501674
- -44.660419
- -26.553346
seeds:
- 10000
- 10001
- 10002
- 10003
