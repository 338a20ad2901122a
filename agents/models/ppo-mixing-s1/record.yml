# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -36.68988
- -46.22447
- -52.0826
- -50.926758
seeds:
- 10000
- 10001
- 10002
- 10003
