# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- 4.103297
- 5.149076
- -8.563902
- -2.014852
seeds:
- 10000
- 10001
- 10002
- 10003
