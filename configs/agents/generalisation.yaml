# `make generalisation` (python -m seg_env.agents.generalisation): PPO trained with and without
# domain randomisation, scored on every split of two generalisation suites; the section
# "Generalisation" of docs/benchmarks.md.
#
# Both conditions train with the zoo config (configs/agents/ppo.yml) on the same training seeds
# and the same env seeds, so they differ only in the rules their episodes draw.
task: mixing
suites: [fall_rule, material]
training_seeds: [0, 1, 2]
# training env i of training seed s starts at env_seed + 1000 s + i: here inside the fall_rule
# suite's train split (50000..59999), as `seg-env train --suite fall_rule --seed s` starts it
env_seed: 50000
timesteps: null # null: the zoo config's n_timesteps
conditions:
  # the nominal rules of the scenario: what `seg-env train --suite fall_rule` trains on
  nominal: {}
  # the material drawn per episode, wider than the material suite's narrow train range and
  # narrower than its wider_material test range; the fall rule stays rigid
  randomised:
    randomize:
      dynamics:
        restitution: {uniform: [0.3, 0.7]}
        friction: {uniform: [0.0, 0.1]}
        angle_of_repose: {uniform: [18.0, 30.0]}
      profile:
        edge_ratio: {uniform: [0.2, 0.5]}
evaluation:
  seeds: 16 # the first 16 seeds of every split
  max_cycles: 200
  schedules: all # every schedule of the task (or a list); random is always among them
  mpc_k: 32 # the clairvoyant mpc (the benchmark protocol's K and H), each split's score of 1
  mpc_h: 10
