# PPO on Pendulum-v1 run to the rl-baselines3-zoo budget of 100k steps, no early stop: the
# settings of pendulum_ppo.yaml (the zoo's gae_lambda 0.95, lr 1e-3, without gSDE: a
# state-independent Gaussian) with gamma 0.95 where the zoo has 0.9, 2 envs of 2048 steps (the
# zoo's 4 x 1024: the same 4096 a rollout), 30 epochs where it has 10, and an initial std of
# e^0.5. Tuned on seeds 11-15 only, confirmed on 16-20, so that seeds 1-3 of the learning table
# are seeds it was not tuned on: mean over the five policies of 100 fixed fresh episodes
# (`ddsrl eval POLICY --episodes 100 --seed 7`, where the DP optimum gets -145.6): -167.4 with
# the zoo's 4 x 1024 and 20 epochs (this file until 2026-12-22), -162.3 as here (seeds 16-20:
# -170.9 and -165.0); the worst 10 episodes -363.2 and -341.6. A sweep of 30 variations
# (gamma 0.93-0.97, gae_lambda 0.9-0.98, lr, hidden sizes, observation or reward
# normalization, minibatch, clip, epochs, n_steps) found nothing else outside +-3.
env: Pendulum-v1
algorithm: ppo
seed: 1
envs: 2
stop:
  env_steps: 100000
eval:
  episodes: 20
policy:
  hidden: [64, 64]
  activation: tanh
  init_log_std: 0.5
ppo:
  n_steps: 2048
  gamma: 0.95
  gae_lambda: 0.95
  epochs: 30
  minibatch_size: 64
  clip_range: 0.2
  anneal_clip: false
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: 0.001
  anneal_lr: true
