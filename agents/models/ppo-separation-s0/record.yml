# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -27.213705
- 3.062356
- -22.130006
- -2.017904
seeds:
- 10000
- 10001
- 10002
- 10003
