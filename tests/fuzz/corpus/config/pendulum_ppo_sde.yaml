# PPO on Pendulum-v1, after the rl-baselines3-zoo settings (n_envs 4, n_steps 1024, gamma 0.9,
# gae_lambda 0.95, 10 epochs, lr 1e-3) without gSDE: a state-independent Gaussian instead.
env: Pendulum-v1
algorithm: ppo
seed: 1
envs: 4
stop:
  env_steps: 200000
  target_return: -250
eval:
  episodes: 20
  every: 20000
policy:
  hidden: [64, 64]
  activation: tanh
  init_log_std: 0.0
  sde: true
  sde_sample_freq: 4
ppo:
  n_steps: 1024
  gamma: 0.9
  gae_lambda: 0.95
  epochs: 10
  minibatch_size: 64
  clip_range: 0.2
  anneal_clip: false
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: 0.001
  anneal_lr: true
