#!/usr/bin/env bash
# The main job: set up, build, and run it. Until the fleet exists this is the environment demo:
# for every environment a one-core speed benchmark and episodes of a simple controller.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/build.sh"
exec "${DDSRL_BUILD_DIR:-$root/build}/ddsrl" env demo "$@"
