# Written by `make baselines`: the returns this model replays to. Re-record (run make baselines)
# whenever the dynamics change.
env: seg_env/VibratoryMixing-v1
max_cycles: 200
returns:
- -27.399233
- -27.549934
- -48.441043
- -52.702887
seeds:
- 10000
- 10001
- 10002
- 10003
