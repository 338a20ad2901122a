# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -7.2164
- -2.051183
- 5.078219
- -0.865426
seeds:
- 10000
- 10001
- 10002
- 10003
