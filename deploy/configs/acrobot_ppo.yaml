# PPO on Acrobot-v1, after the rl-baselines3-zoo settings (ppo.yml, Acrobot-v1: 16 envs,
# n_steps 256, gae_lambda 0.94, gamma 0.99, 4 epochs, ent_coef 0, normalized observations),
# budget 500k steps.
env: Acrobot-v1
algorithm: ppo
seed: 1
envs: 16
stop:
  env_steps: 500000
  target_return: -100
eval:
  episodes: 20
  every: 40960
policy:
  hidden: [64, 64]
  activation: tanh
  normalize_obs: true
ppo:
  n_steps: 256
  gamma: 0.99
  gae_lambda: 0.94
  epochs: 4
  minibatch_size: 64
  clip_range: 0.2
  anneal_clip: false
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: 0.0003
  anneal_lr: false
