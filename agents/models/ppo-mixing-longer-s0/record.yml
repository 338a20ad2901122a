# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -13.801
- -17.433923
- -20.16556
- -20.184453
seeds:
- 10000
- 10001
- 10002
- 10003
