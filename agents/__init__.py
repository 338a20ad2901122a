"""Controllers of seg_env: fixed excitation schedules, PPO baselines, the benchmark harness."""
