# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- 6.003328
- -4.428562
- 1.85846
- 2.917444
seeds:
- 10000
- 10001
- 10002
- 10003
