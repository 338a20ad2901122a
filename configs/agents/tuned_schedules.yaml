# Schedules found by `seg-env sweep` (agents/sweep.py): each is a family of agents/schedules.py
# with the best parameters of its sweep; `seg-env evaluate NAME` and `benchmark` take them.
inverse_tuned:
  env: seg_env/VibratoryMixing-v1
  family: inverse
  params:
    centre: 1.6316
    wall: 0.0144
  rescore: -24.3782
  sweep: configs/sweeps/inverse.yaml
  tuning_score: -25.3785
