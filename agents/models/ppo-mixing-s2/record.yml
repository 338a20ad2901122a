# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -55.740987
- -55.692681
- -48.557824
- -48.393105
seeds:
- 10000
- 10001
- 10002
- 10003
