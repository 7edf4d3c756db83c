# DAgger on CartDoublePole-v0 through the fleet (`ddsrl launch`): 2 actor processes act with
# the learner's broadcast policy (the LQR expert drives each actor's first chunk), the
# full-state LQR controller labels every step inside each actor process, the labelled chunks
# reach the learner through the replay's on-policy queue, and the learner fits the aggregate
# (2000 Adam steps per update: one DAgger round of 100 labels per policy version) and
# broadcasts the weights. Stops at a deterministic evaluation of 950 steps (20 episodes of up
# to 1000), or at 2000 labels. `--set imitation.method=bc|dart` runs behaviour cloning or DART
# (fixed noise) the same way (README, "Imitation").
env: CartDoublePole-v0
algorithm: imitation
seed: 1
envs: 2
fleet:
  actors: 2
stop:
  env_steps: 2000
  target_return: 950
eval:
  episodes: 20
  every: 100
policy:
  hidden: [64, 64]
  activation: tanh
  normalize_obs: true
imitation:
  method: dagger
  expert: lqr
  n_steps: 50        # per actor and version: 2 actors x 1 env x 50 = 100 labels per round
  episode_steps: 100 # collection episodes cut after 100 steps (evaluation episodes run to 1000)
  beta: 0.0          # the learner alone drives after the first round (Ross et al. 2011)
  noise: 1.0         # DART: Gaussian std [N] (force limit 20)
  learning_rate: 0.001
  batch_size: 64
  updates_per_round: 2000
