# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -40.136437
- -31.165228
- -31.283967
- -33.025466
seeds:
- 10000
- 10001
- 10002
- 10003
