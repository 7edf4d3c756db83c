#!/usr/bin/env python3
"""Trains every preset of the learning-target table on several seeds with `ddsrl train --json`
and prints the table as Markdown: per-seed deterministic evaluation (20 episodes), the median,
the target, env steps used and wall seconds.

Usage: learning_table.py [--ddsrl build/ddsrl] [--seeds 1,2,3] [--only NAME ...]
"""
import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ROWS = [  # preset, env, algorithm, budget, target
    ("cartpole_dqn", "CartPole-v1", "DQN", 100_000, 475),
    ("cartpole_ppo", "CartPole-v1", "PPO", 100_000, 475),
    ("cartpole_a2c", "CartPole-v1", "A2C", 500_000, 475),
    ("cartpole_trpo", "CartPole-v1", "TRPO", 100_000, 475),
    ("acrobot_dqn", "Acrobot-v1", "DQN", 100_000, -100),
    ("acrobot_ppo", "Acrobot-v1", "PPO", 500_000, -100),
    ("mountaincar_dqn", "MountainCar-v0", "DQN", 150_000, -120),
    ("pendulum_ppo", "Pendulum-v1", "PPO", 200_000, -250),
    ("pendulum_trpo", "Pendulum-v1", "TRPO", 200_000, -250),
    ("reaction_diffusion_ppo", "ReactionDiffusion-v0", "PPO", 500_000, None),
]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--ddsrl", default=str(ROOT / "build" / "ddsrl"))
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--only", nargs="*")
    a = p.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    print("| env | algorithm | budget | target | per seed (eval mean of 20) | median | env steps | wall s |")
    print("|---|---|---:|---:|---|---:|---|---|")
    for preset, env, algo, budget, target in ROWS:
        if a.only and preset not in a.only:
            continue
        config = ROOT / "deploy" / "configs" / f"{preset}.yaml"
        if not config.exists():
            print(f"| {env} | {algo} | {budget} | {target} | no preset yet | | | |")
            continue
        results = []
        for seed in seeds:
            run = subprocess.run([a.ddsrl, "train", str(config), "--seed", str(seed), "--json"],
                                 capture_output=True, text=True)
            if run.returncode != 0:
                sys.exit(f"{preset} seed {seed}: {run.stderr.strip()}")
            results.append(json.loads(run.stdout.strip().splitlines()[-1]))
        means = [r["eval_mean"] for r in results]
        print(f"| {env} | {algo} | {budget // 1000}k | {target if target is not None else 'see README'} | "
              f"{', '.join(f'{m:.1f}' for m in means)} | {statistics.median(means):.1f} | "
              f"{', '.join(str(r['env_steps']) for r in results)} | "
              f"{', '.join('%.1f' % r['wall_seconds'] for r in results)} |", flush=True)


if __name__ == "__main__":
    main()
