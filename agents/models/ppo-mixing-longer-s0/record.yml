# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -41.066122
- -19.135395
- -11.605817
- -15.428897
seeds:
- 10000
- 10001
- 10002
- 10003
