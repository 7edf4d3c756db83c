# TRPO on CartPole-v1: the rl-baselines3-zoo settings (trpo.yml, CartPole-v1: 2 envs,
# n_steps 512, cg_damping 1e-3, gae_lambda 0.98, gamma 0.99, critic lr 1e-3 with 20 updates),
# sb3-contrib's defaults otherwise (max KL 0.01, 15 CG iterations, shrink 0.8 up to 10 times).
env: CartPole-v1
algorithm: trpo
seed: 1
envs: 2
stop:
  env_steps: 100000
  target_return: 475
eval:
  episodes: 20
  every: 10240
policy:
  hidden: [64, 64]
  activation: tanh
trpo:
  n_steps: 512
  gamma: 0.99
  gae_lambda: 0.98
  max_kl: 0.01
  cg_iterations: 15
  cg_damping: 0.001
  critic_epochs: 20
  critic_minibatch: 512
  critic_learning_rate: 0.001
