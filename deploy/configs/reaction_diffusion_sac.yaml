# SAC on ReactionDiffusion-v0 (16 sensors, 8 actuators in [-5, 5]; no zoo entry). Rewards
# scaled by 0.01 (Haarnoja et al.'s reward scale: unscaled, the costs of the early unstable
# episodes, up to 1e5, left the critics' targets beyond what Adam's steps fit and the actor
# saturated; the temperature rose to 14), a replay of 50k so that those episodes leave it, a
# linear actor (the problem is linear-quadratic: a linear map of the sensors cloned from the
# LQR controller costs 1.2 times the LQR's) with [64, 64] critics, a quarter gradient step per
# env step, and no bias on the actor's mean (action_bias: false): with one, SAC ended at a biased
# equilibrium (constant actions of 2-5 holding a steady non-zero profile, 15-29 times the LQR's
# cost, action cost alone about 0.01 * 8 * 3^2 per step); without it the zero profile is an
# equilibrium of the closed loop, as of the LQR's (1.4-1.9 times the LQR's cost), see the README's "Continuous
# control" section.
env: ReactionDiffusion-v0
algorithm: sac
seed: 1
envs: 4
stop:
  env_steps: 500000
eval:
  episodes: 20
policy:
  hidden: []
  activation: relu
sac:
  gamma: 0.99
  tau: 0.005
  learning_rate: 0.001
  batch_size: 256
  ent_coef: auto
  reward_scale: 0.01
  critic_hidden: [64, 64]
  buffer_size: 50000
  learning_starts: 256
  samples_per_insert: 64
  action_bias: false
