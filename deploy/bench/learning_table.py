#!/usr/bin/env python3
"""Trains every preset of the learning-target table on several seeds with `ddsrl train --json`
and prints the table as Markdown: per-seed deterministic evaluation (20 episodes), the median,
the target, env steps used and wall seconds; for environments with a reference controller, the
controller's return on the very episodes each seed's evaluation used.

`ddsrl train --seed S` evaluates on the episodes of evaluation seed S + 1000, `ddsrl eval --seed
X` on those of X + 2000 (unsigned 64-bit arithmetic), so `ddsrl eval --controller C --seed
(S - 1000) mod 2^64` plays the same 20 episodes as the training's evaluation.

Usage: learning_table.py [--ddsrl build/ddsrl] [--seeds 1,2,3] [--only NAME ...] [--wide N]

--wide N also plays each seed's policy on N more episodes (`ddsrl eval POLICY --episodes N
--seed 7`, the same N for every policy) and, where a reference controller exists, the
controller on those N: 20 episodes' initial states move a mean by tens (Pendulum-v1's optimum
by a standard error of about 16), N = 1000 by about 2.
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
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
    ("pendulum_sac", "Pendulum-v1", "SAC", 20_000, -160),
    ("pendulum_td3", "Pendulum-v1", "TD3", 20_000, -160),
    ("mountaincar_continuous_td3", "MountainCarContinuous-v0", "TD3", 50_000, 93),
    ("cart_double_pole_sac", "CartDoublePole-v0", "SAC", 500_000, 950),
    ("reaction_diffusion_sac", "ReactionDiffusion-v0", "SAC", 500_000, None),
    ("cartpole_reinforce", "CartPole-v1", "REINFORCE", 500_000, 475),
    ("pendulum_ppo_100k", "Pendulum-v1", "PPO", 100_000, -175),
    ("pendulum_trpo_100k", "Pendulum-v1", "TRPO", 100_000, -175),
]
# The reference controllers of `ddsrl eval --controller` for an environment, where they exist:
# Pendulum-v1's dp is its optimal control to within a grid's resolution, so it bounds what a
# policy can reach on the very episodes a seed is judged on (their initial states vary the mean
# of 20 by tens); MPC plans on the environment itself but can end in a local optimum.
REFERENCE = {"Pendulum-v1": ["demo", "mpc", "dp"], "ReactionDiffusion-v0": ["lqr"], "CartDoublePole-v0": ["lqr"]}
# Where the target is a cost relative to a controller's (returns are negated costs there): the
# per-seed ratio of the policy's cost to the controller's on the same episodes, and its median.
COST_RATIO = {"ReactionDiffusion-v0": "lqr"}


def eval_mean(ddsrl, what, episodes, seed):
    """The mean return of `ddsrl eval` of a policy file or of `--controller C --env ID` (`what`)
    on `episodes` episodes of evaluation seed `seed`."""
    run = subprocess.run([ddsrl, "eval", *what, "--episodes", str(episodes), "--seed", str(seed), "--json"],
                         capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"eval {' '.join(what)}: {run.stderr.strip()}")
    return json.loads(run.stdout.strip().splitlines()[-1])["eval_mean"]


def reference_on_training_episodes(ddsrl, controller, env, seed):
    """The controller's mean return on the 20 episodes `ddsrl train --seed seed` evaluates on."""
    return eval_mean(ddsrl, ["--controller", controller, "--env", env], 20, (seed - 1000) % 2**64)


# The wide evaluation's episodes: those of evaluation seed 7, the same for every policy.
WIDE_SEED = 7


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--ddsrl", default=str(ROOT / "build" / "ddsrl"))
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--only", nargs="*")
    p.add_argument("--wide", type=int, default=0, help="episodes of the wide evaluation (0: none)")
    a = p.parse_args()
    work = tempfile.TemporaryDirectory(prefix="learning-table-")
    wide_reference = {}  # (controller, env) -> its mean on the wide episodes, played once
    seeds = [int(s) for s in a.seeds.split(",")]
    print("| env | algorithm | budget | target | per seed (eval mean of 20) | median | env steps | wall s | "
          "reference controller, same episodes |" + (f" on {a.wide} episodes: per seed, median; reference |" if a.wide else ""))
    print("|---|---|---:|---:|---|---:|---|---|---|" + ("---|" if a.wide else ""))
    for preset, env, algo, budget, target in ROWS:
        if a.only and preset not in a.only:
            continue
        config = ROOT / "deploy" / "configs" / f"{preset}.yaml"
        if not config.exists():
            print(f"| {env} | {algo} | {budget} | {target} | no preset yet | | | | |" + (" |" if a.wide else ""))
            continue
        results = []
        wide = []
        for seed in seeds:
            policy = str(Path(work.name) / f"{preset}-{seed}.bin")
            run = subprocess.run([a.ddsrl, "train", str(config), "--seed", str(seed), "--json", "--out", policy],
                                 capture_output=True, text=True)
            if run.returncode != 0:
                sys.exit(f"{preset} seed {seed}: {run.stderr.strip()}")
            results.append(json.loads(run.stdout.strip().splitlines()[-1]))
            if a.wide:
                wide.append(eval_mean(a.ddsrl, [policy], a.wide, WIDE_SEED))
        means = [r["eval_mean"] for r in results]
        reference = ""
        if env in REFERENCE:
            cells = []
            for controller in REFERENCE[env]:
                returns = [reference_on_training_episodes(a.ddsrl, controller, env, seed) for seed in seeds]
                cells.append(f"{controller}: " + ", ".join(f"{m:.1f}" for m in returns))
                if COST_RATIO.get(env) == controller:
                    ratios = [m / r for m, r in zip(means, returns)]
                    cells.append(f"cost / {controller}'s: " + ", ".join(f"{x:.2f}" for x in ratios) +
                                 f" (median {statistics.median(ratios):.2f})")
            reference = "; ".join(cells)
        wide_cell = ""
        if a.wide:
            wide_cell = ", ".join(f"{m:.1f}" for m in wide) + f"; median {statistics.median(wide):.1f}"
            for controller in REFERENCE.get(env, []):
                if (controller, env) not in wide_reference:
                    wide_reference[controller, env] = eval_mean(a.ddsrl, ["--controller", controller, "--env", env],
                                                                a.wide, WIDE_SEED)
                wide_cell += f"; {controller} %.1f" % wide_reference[controller, env]
            wide_cell += " |"
        print(f"| {env} | {algo} | {budget // 1000}k | {target if target is not None else 'see README'} | "
              f"{', '.join(f'{m:.1f}' for m in means)} | {statistics.median(means):.1f} | "
              f"{', '.join(str(r['env_steps']) for r in results)} | "
              f"{', '.join('%.1f' % r['wall_seconds'] for r in results)} | {reference} |" + (f" {wide_cell}" if wide_cell else ""),
              flush=True)


if __name__ == "__main__":
    main()
