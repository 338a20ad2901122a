# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- -12.505525
- 0.701514
- 4.895819
- -3.368541
seeds:
- 10000
- 10001
- 10002
- 10003
