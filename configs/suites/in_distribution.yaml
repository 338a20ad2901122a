# In distribution: the material varies within one range, and every split draws from it; only
# the seeds differ. A controller that does well here and badly on the other suites has learned
# its training beds, not the task.
description: the same material distribution in every split (restitution, surface flow, wall layer)
task: mixing
train:
  seeds: [30000, 39999]
  randomize: &material
    dynamics:
      restitution: {uniform: [0.4, 0.6]}
      angle_of_repose: {uniform: [20.0, 28.0]}
    profile:
      edge_ratio: {uniform: [0.25, 0.45]}
validation: {seeds: [40000, 40999], randomize: *material}
test:
  same_material: {seeds: [41000, 41999], randomize: *material}
