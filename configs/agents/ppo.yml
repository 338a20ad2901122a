# PPO hyperparameters in rl-baselines3-zoo's format (rl_zoo3 2.9.2 reads it as it is:
#   python -m rl_zoo3.train --algo ppo --env seg_env/VibratoryMixing-v1 --gym-packages seg_env
#     --conf-file configs/agents/ppo.yml
# and `--conf-file seg_env.agents.zoo_hyperparams` is the same table as a python module).
#
# rl_zoo3 takes an env's entry as it stands (it merges nothing into it; a `default:` entry would
# only stand in for an env the file does not list), so every registered id has a complete
# entry: the shared block `base` merged in with YAML's merge key (`<<: *base`, one source),
# then what the env changes. `base` is not an env id: rl_zoo3 and `seg-env train` never pick it,
# and an id the file does not list is an error, not a silent fallback.
#
# `!!float` for numbers PyYAML would read as strings; `lin_X` is a learning rate (or clip
# range) falling linearly from X to 0 over training; `policy_kwargs` is a `dict(...)` string.
# `env_kwargs` are the registered defaults, written out: rl_zoo3 passes them to its training
# envs (not to its evaluation env, which gets only --env-kwargs / --eval-env-kwargs from the
# command line, and so the registered defaults too); `--env-kwargs` on the command line
# replaces the whole dict.
base: &base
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
  env_kwargs: {obs: features, action: continuous}

# One entry per registered id (seg_env/envs/registry.py); a new version of a task gets its own
# entry, `<<: *base` and its changes (or an anchor of its task's entry, `<<: *mixing`).
seg_env/VibratoryMixing-v1:
  <<: *base
  gamma: 0.99

seg_env/VibratorySeparation-v1:
  <<: *base
  gamma: 0.98
