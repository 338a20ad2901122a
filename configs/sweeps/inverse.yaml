# seg-env sweep configs/sweeps/inverse.yaml [--backend ray]: the `inverse` schedule's wall and
# centre lifts (rows) on the mixing task. Tuning seeds score every trial; the best parameters
# and the starting point are scored again on the fresh re-score seeds. Neither set holds an
# evaluation seed of the benchmark (10000..19999) or a training seed.
name: inverse_tuned
env: seg_env/VibratoryMixing-v1
schedule: inverse
params:
  wall: {low: 0.0, high: 5.0}
  centre: {low: 0.0, high: 5.0}
start: {wall: 5.0, centre: 0.0}   # the built-in inverse schedule (configs/agents/schedules.yaml)
trials: 24
tuning_seeds: {first: 20000, count: 16}
rescore_seeds: {first: 30000, count: 32}
max_cycles: 200
sampler_seed: 0
