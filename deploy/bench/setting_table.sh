#!/usr/bin/env bash
# The README's fleet-settings tables (replay shards, learners): a preset through `ddsrl launch`
# with 4 actors, each value of one fleet setting interleaved with the others, seeds 1-3. One
# line per run: value, seed, evaluation, env steps of the weights that met the target, launch
# seconds, env steps/s, updates.
#   deploy/bench/setting_table.sh CONFIG SETTING "VALUES" [BUILD_DIR]
#   deploy/bench/setting_table.sh cartpole_dqn fleet.replay_shards "1 2"
#   deploy/bench/setting_table.sh cartpole_ppo fleet.learners "1 2"
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
config="$1" setting="$2" values="$3"
ddsrl="${4:-$root/build}/ddsrl"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "${setting#fleet.} seed eval env_steps launch_s steps_per_s updates"
for seed in 1 2 3; do
  for value in $values; do
    "$ddsrl" launch "$root/deploy/configs/$config.yaml" --actors 4 --set seed="$seed" \
        --set "$setting=$value" --run-dir "$tmp/run-$value-$seed" --domain $((60 + value * 5 + seed)) \
        --json 2>/dev/null | tail -1 | python3 -c "
import json, sys
d = json.loads(sys.stdin.read())
print('$value', $seed, d.get('eval_mean'), d.get('evaluated_env_steps'), round(d.get('launch_seconds', 0), 1),
      round(d.get('steps_per_second', 0)), d.get('updates'))"
  done
done
