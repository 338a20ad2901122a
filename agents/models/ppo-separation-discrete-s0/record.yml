# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratorySeparation-v1
max_cycles: 200
returns:
- 6.399336
- 4.334639
- 4.196098
- 6.534834
seeds:
- 10000
- 10001
- 10002
- 10003
