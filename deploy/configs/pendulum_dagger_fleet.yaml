# DAgger on Pendulum-v1 through the fleet (`ddsrl launch`): 2 actor processes act with the
# learner's broadcast policy (the expert drives each actor's first chunk), an MPC expert
# (receding-horizon iLQR on the environment's own model, planned from scratch every step, as in
# pendulum_imitation.yaml) labels every step inside each actor process, the labelled chunks reach
# the learner through the replay's on-policy queue, and the learner fits the aggregate (2000
# Adam steps per version) and broadcasts the weights. Collection episodes are cut at 100 steps;
# evaluation episodes run to Pendulum's 200. Stops at a deterministic evaluation of -200
# (20 episodes), or at 3000 labels (README, "Imitation").
env: Pendulum-v1
algorithm: imitation
seed: 1
envs: 2
fleet:
  actors: 2
stop:
  env_steps: 3000
  target_return: -200
eval:
  episodes: 20
  every: 100
policy:
  hidden: [64, 64]
  activation: tanh
  normalize_obs: true
imitation:
  method: dagger
  expert: mpc
  expert_warm_start: false
  n_steps: 50        # per actor and version: 2 actors x 1 env x 50 = 100 labels per round
  episode_steps: 100
  beta: 0.0
  noise: 0.5         # DART: Gaussian std [N m] (torque limit 2)
  learning_rate: 0.001
  batch_size: 64
  updates_per_round: 2000
