# Out of distribution in the fall rule: the rule of the fall is itself uncertain (docs/model.md:
# rigid, unzip and synchronous_drop each match some references and miss others). Train on the
# default rigid fall, test on the other two.
description: train on the rigid fall, test on unzip and synchronous_drop
task: mixing
train: {seeds: [50000, 59999]}
validation: {seeds: [60000, 60999]}
test:
  unzip:
    seeds: [61000, 61999]
    randomize: {dynamics: {fall: {fixed: unzip}}}
  synchronous_drop:
    seeds: [62000, 62999]
    randomize: {dynamics: {fall: {fixed: synchronous_drop}}}
