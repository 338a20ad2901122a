# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -33.889481
- -37.349102
- -35.949094
- -29.747044
seeds:
- 10000
- 10001
- 10002
- 10003
