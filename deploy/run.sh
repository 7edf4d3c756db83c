#!/usr/bin/env bash
# The main job: set up, build, and run a fleet: `ddsrl launch` with no config runs the
# CartPole-v1 PPO preset with 4 actor processes, one replay and one learner over Fast DDS,
# until its stopping rule, and leaves a run folder under runs/. Extra arguments go to
# `ddsrl launch`, e.g. deploy/run.sh deploy/configs/cartpole_dqn.yaml --actors 3
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/build.sh"
exec "${DDSRL_BUILD_DIR:-$root/build}/ddsrl" launch "$@"
