# PPO on ReactionDiffusion-v0 (16 sensors, 8 actuators in [-5, 5]) with normalized
# observations and rewards (returns span four orders of magnitude); the task's reference points are zero control and the full-state LQR
# (ddsrl eval --controller zero|lqr --env ReactionDiffusion-v0).
env: ReactionDiffusion-v0
algorithm: ppo
seed: 1
envs: 8
stop:
  env_steps: 500000
eval:
  episodes: 20
policy:
  hidden: [64, 64]
  activation: tanh
  init_log_std: 0.0
  normalize_obs: true
  normalize_reward: true
ppo:
  n_steps: 256
  gamma: 0.99
  gae_lambda: 0.95
  epochs: 10
  minibatch_size: 256
  clip_range: 0.2
  anneal_clip: false
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: 0.0003
  anneal_lr: true
