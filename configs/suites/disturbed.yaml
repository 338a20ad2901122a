# The material suite's training, tested under disturbances: noisy and late sensors, lagging
# and faulty actuators (seg_env.envs.disturbances), on the training distribution.
description: trained undisturbed; tested with observation noise and delay, action lag, a stuck zone and a weak actuator
task: mixing
train:
  seeds: [90000, 99999]
  randomize: &narrow
    dynamics:
      restitution: {uniform: [0.45, 0.55]}
      friction: {uniform: [0.0, 0.05]}
      angle_of_repose: {uniform: [22.0, 26.0]}
    profile:
      edge_ratio: {uniform: [0.3, 0.4]}
validation: {seeds: [100000, 100999], randomize: *narrow}
test:
  sensors:
    seeds: [101000, 101999]
    randomize: *narrow
    disturbances:
      - {kind: observation_noise, std: 0.05}
      - {kind: observation_delay, delay: 2}
  actuators:
    seeds: [102000, 102999]
    randomize: *narrow
    disturbances:
      - {kind: action_lag, lag: 2}
      - {kind: stuck_zone, zone: 2, value: -1.0}
      - {kind: lift_gain, gain: 0.7}
