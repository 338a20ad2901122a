# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -31.496488
- -13.371483
- -21.793105
- -11.250637
seeds:
- 10000
- 10001
- 10002
- 10003
