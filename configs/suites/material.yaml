# Out of distribution in the material and the intruders: train on a narrow material range with
# medium intruders; test on a wider range, and on large intruders (their own start beds).
description: a narrow material range and medium intruders in training; a wider range, and large intruders, in test
task: mixing
train:
  seeds: [70000, 79999]
  randomize: &narrow
    dynamics:
      restitution: {uniform: [0.45, 0.55]}
      friction: {uniform: [0.0, 0.05]}
      angle_of_repose: {uniform: [22.0, 26.0]}
    profile:
      edge_ratio: {uniform: [0.3, 0.4]}
validation: {seeds: [80000, 80999], randomize: *narrow}
test:
  wider_material:
    seeds: [81000, 81999]
    randomize:
      dynamics:
        restitution: {uniform: [0.2, 0.8]}
        friction: {uniform: [0.0, 0.2]}
        angle_of_repose: {uniform: [14.0, 36.0]}
      profile:
        edge_ratio: {uniform: [0.15, 0.6]}
  large_intruders: {seeds: [82000, 82999], randomize: *narrow, scenario: mixing_large}
