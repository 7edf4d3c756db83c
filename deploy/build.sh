#!/usr/bin/env bash
# Installs what the build needs (deploy/setup.sh), then configures and builds ddsrl into
# build/ (or $DDSRL_BUILD_DIR). Extra arguments go to CMake's configure step, e.g.
#   deploy/build.sh -DDDSRL_SANITIZE=ON
# Safe to run again: an up-to-date build only re-checks its inputs.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${DDSRL_BUILD_DIR:-$root/build}"

"$root/deploy/setup.sh"
cmake -S "$root" -B "$build" "$@" >/dev/null
cmake --build "$build" -j "$(nproc)"
