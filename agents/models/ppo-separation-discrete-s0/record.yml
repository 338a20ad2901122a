# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- 3.35565
- 6.42894
- 5.099825
- 4.365007
seeds:
- 10000
- 10001
- 10002
- 10003
