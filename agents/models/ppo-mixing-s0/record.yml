# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -65.399526
- -51.822134
- -61.322834
- -53.008737
seeds:
- 10000
- 10001
- 10002
- 10003
