# PPO hyperparameters in rl-baselines3-zoo's format: keyed by env id, with a `default:` block
# that every env starts from; `!!float` for numbers PyYAML would read as strings; `lin_X` is a
# learning rate (or clip range) falling linearly from X to 0 over training.
default:
  policy: MlpPolicy
  n_envs: 16
  n_timesteps: !!float 2e5
  n_steps: 128
  batch_size: 256
  n_epochs: 5
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64])"

# Every version of a task takes the same block (a YAML anchor, one source).
seg_env/VibratoryMixing-v1: &mixing
  gamma: 0.99
  env_kwargs: {obs: features, action: continuous}
seg_env/VibratoryMixing-v2: *mixing

seg_env/VibratorySeparation-v1: &separation
  gamma: 0.98
  env_kwargs: {obs: features, action: continuous}
seg_env/VibratorySeparation-v2: *separation
