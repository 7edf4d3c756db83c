# TRPO on Pendulum-v1, after the rl-baselines3-zoo settings (trpo.yml, Pendulum-v1: 2 envs,
# n_steps 1024, gamma 0.9, gae_lambda 0.95, 20 critic updates, critic lr 1e-3) without gSDE.
env: Pendulum-v1
algorithm: trpo
seed: 1
envs: 2
stop:
  env_steps: 200000
  target_return: -250
eval:
  episodes: 20
  every: 20480
policy:
  hidden: [64, 64]
  activation: tanh
trpo:
  n_steps: 1024
  gamma: 0.9
  gae_lambda: 0.95
  max_kl: 0.01
  cg_iterations: 15
  cg_damping: 0.1
  critic_epochs: 20
  critic_minibatch: 128
  critic_learning_rate: 0.001
