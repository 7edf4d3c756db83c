#!/usr/bin/env bash
# The README's replay-shards table: CartPole DQN through `ddsrl launch`, 4 actors, 1 and 2
# replay shards interleaved, seeds 1-3. One line per run: shards, seed, evaluation, env steps of
# the weights that met the target, launch seconds, env steps/s, updates.
#   deploy/bench/shard_table.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
ddsrl="${1:-$root/build}/ddsrl"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "shards seed eval env_steps launch_s steps_per_s updates"
for seed in 1 2 3; do
  for shards in 1 2; do
    "$ddsrl" launch "$root/deploy/configs/cartpole_dqn.yaml" --actors 4 --set seed="$seed" \
        --set fleet.replay_shards="$shards" --run-dir "$tmp/run-$shards-$seed" --domain $((60 + shards * 5 + seed)) \
        --json 2>/dev/null | tail -1 | python3 -c "
import json, sys
d = json.loads(sys.stdin.read())
print($shards, $seed, d.get('eval_mean'), d.get('evaluated_env_steps'), round(d.get('launch_seconds', 0), 1),
      round(d.get('steps_per_second', 0)), d.get('updates'))"
  done
done
