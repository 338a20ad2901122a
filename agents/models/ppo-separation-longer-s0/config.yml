env_id: seg_env/VibratorySeparation-v1
algo: ppo
seed: 0
n_timesteps: 600000
policy: MlpPolicy
n_envs: 16
n_steps: 128
batch_size: 256
n_epochs: 5
gamma: 0.98
gae_lambda: 0.95
learning_rate: lin_3e-4
clip_range: 0.2
ent_coef: 0.0
policy_kwargs: dict(net_arch=[64, 64])
env_kwargs:
  obs: features
  action: continuous
