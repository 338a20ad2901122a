# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -28.768336
- -33.836732
- -12.685142
- -43.208611
seeds:
- 10000
- 10001
- 10002
- 10003
