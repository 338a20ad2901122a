# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -0.060811
- 0.991062
- -0.355272
- 5.139618
seeds:
- 10000
- 10001
- 10002
- 10003
