#!/usr/bin/env python3
"""Runs fleets with `ddsrl launch --json` on several seeds and prints a Markdown table: per seed
the deterministic evaluation (20 episodes) that stopped the run, env steps, and the wall time
of the whole command (from launch to the target: start-up, discovery, training, shutdown),
with medians. A benchmark, not a test: the machine is shared, so read medians.

Usage: fleet_table.py [--ddsrl build/ddsrl] [--seeds 1,2,3] [--actors 4] [--only NAME ...]
"""
import argparse
import json
import statistics
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ROWS = [  # preset, env, algorithm, budget, target
    ("cartpole_ppo", "CartPole-v1", "PPO", 100_000, 475),
    ("cartpole_dqn", "CartPole-v1", "DQN", 100_000, 475),
    ("pendulum_ppo", "Pendulum-v1", "PPO", 200_000, -250),
]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--ddsrl", default=str(ROOT / "build" / "ddsrl"))
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--actors", type=int, default=4)
    p.add_argument("--only", nargs="*")
    p.add_argument("--set", nargs="*", default=[], help="extra overrides for every run")
    a = p.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    print(f"| env | algorithm | budget | target | per seed: eval / env steps / launch s | median eval | "
          f"median launch s | median steps/s |")
    print("|---|---|---:|---:|---|---:|---:|---:|")
    for preset, env, algo, budget, target in ROWS:
        if a.only and preset not in a.only:
            continue
        runs = []
        for seed in seeds:
            with tempfile.TemporaryDirectory() as tmp:
                cmd = [a.ddsrl, "launch", str(ROOT / "deploy" / "configs" / f"{preset}.yaml"), "--actors",
                       str(a.actors), "--run-dir", tmp, "--json", "--set", f"seed={seed}"]
                for s in a.set:
                    cmd += ["--set", s]
                out = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
                runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
        cells = ", ".join(f"{r['eval_mean']:.1f} / {r['env_steps']} / {r['launch_seconds']:.1f}" for r in runs)
        print(f"| {env} | {algo} | {budget} | {target} | {cells} | "
              f"{statistics.median(r['eval_mean'] for r in runs):.1f} | "
              f"{statistics.median(r['launch_seconds'] for r in runs):.1f} | "
              f"{statistics.median(r['steps_per_second'] for r in runs):.0f} |", flush=True)


if __name__ == "__main__":
    main()
