# A2C on CartPole-v1: the rl-baselines3-zoo settings (a2c.yml, CartPole-v1: 8 envs,
# ent_coef 0, otherwise Stable-Baselines3's A2C defaults: n_steps 5, gamma 0.99, lr 7e-4,
# RMSprop alpha 0.99 eps 1e-5, vf_coef 0.5, max_grad_norm 0.5), budget 500k steps.
env: CartPole-v1
algorithm: a2c
seed: 1
envs: 8
stop:
  env_steps: 500000
  target_return: 475
eval:
  episodes: 20
  every: 20000
policy:
  hidden: [64, 64]
  activation: tanh
a2c:
  n_steps: 5
  gamma: 0.99
  gae_lambda: 1.0
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: 0.0007
  optimizer: rmsprop
