#!/usr/bin/env python3
"""Every preset through the fleet next to the same preset in one process: for each seed,
`ddsrl train --json` and `ddsrl launch --json` (4 actor processes over Fast DDS), and a Markdown
table of the deterministic evaluations (20 episodes), env steps and wall seconds (train: the
command's own; launch: the whole command, start-up and shutdown included), with medians.
ReactionDiffusion-v0 is judged by the share of the gap between zero control and the LQR
controller that the policy closes, all three evaluated by `ddsrl eval` on the same episodes.
A fleet that met its target is credited with the env steps its judged weights had when the
evaluation started (it keeps stepping while the evaluation runs; `ddsrl train` stops at once).
A benchmark, not a test: the machine is shared, so read medians.

Usage: fleet_table.py [--ddsrl build/ddsrl] [--seeds 1,2,3] [--actors 4] [--only NAME ...]
                      [--qos FILE] [--no-train] [--set key=value ...] [--json] [--wide N]

--wide N also plays every run's policy on N more episodes, the same for every policy (`ddsrl
eval POLICY --episodes N --seed 7`, as learning_table.py --wide does): a last column with
their means and median.
"""
import argparse
import json
import os
import statistics
import subprocess
import tempfile
from pathlib import Path

from fleet_probe import last_json

ROOT = Path(__file__).resolve().parents[2]
WIDE_SEED = 7  # learning_table.py's: the same wide episodes for every policy
ROWS = [  # preset, env, algorithm, budget, target
    ("cartpole_ppo", "CartPole-v1", "PPO", 100_000, 475),
    ("cartpole_dqn", "CartPole-v1", "DQN", 100_000, 475),
    ("cartpole_a2c", "CartPole-v1", "A2C", 500_000, 475),
    ("cartpole_trpo", "CartPole-v1", "TRPO", 100_000, 475),
    ("acrobot_dqn", "Acrobot-v1", "DQN", 100_000, -100),
    ("acrobot_ppo", "Acrobot-v1", "PPO", 500_000, -100),
    ("mountaincar_dqn", "MountainCar-v0", "DQN", 150_000, -120),
    ("pendulum_ppo", "Pendulum-v1", "PPO", 200_000, -250),
    ("pendulum_trpo", "Pendulum-v1", "TRPO", 200_000, -250),
    ("reaction_diffusion_ppo", "ReactionDiffusion-v0", "PPO", 500_000, "80% of zero to LQR"),
    ("pendulum_sac", "Pendulum-v1", "SAC", 20_000, -160),
]




def evaluate(ddsrl, *args):
    out = subprocess.run([ddsrl, "eval", *args, "--json"], capture_output=True, text=True, timeout=900)
    return last_json(out.stdout).get("eval_mean")


def gap_share(ddsrl, policy, references):
    """Share of the zero -> LQR gap a policy file closes, on `ddsrl eval`'s own episodes."""
    mean = evaluate(ddsrl, policy)
    zero, lqr = references
    return None if mean is None else (mean - zero) / (lqr - zero)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--ddsrl", default=str(ROOT / "build" / "ddsrl"))
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--actors", type=int, default=4)
    p.add_argument("--only", nargs="*")
    p.add_argument("--qos", help="Fast DDS profile file for the fleet runs")
    p.add_argument("--no-train", action="store_true", help="fleet rows only")
    p.add_argument("--set", nargs="*", default=[], help="extra overrides for every run")
    p.add_argument("--json", action="store_true", help="also print every run's summary as JSON lines")
    p.add_argument("--wide", type=int, default=0, help="also evaluate every policy on this many episodes")
    a = p.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    references = None
    print(f"| env | algorithm | budget | target | train per seed: eval / env steps / s | median | "
          f"fleet ({a.actors} actors{', ' + os.path.basename(a.qos) if a.qos else ''}) per seed: "
          f"eval / env steps / launch s | median | chunks used |" + (f" {a.wide} episodes: train; fleet |" if a.wide else ""))
    print("|---|---|---:|---|---|---:|---|---:|---:|" + ("---|" if a.wide else ""))
    for preset, env, algo, budget, target in ROWS:
        if a.only and preset not in a.only:
            continue
        config = str(ROOT / "deploy" / "configs" / f"{preset}.yaml")
        if preset == "reaction_diffusion_ppo" and references is None:
            references = (evaluate(a.ddsrl, "--controller", "zero", "--env", env),
                          evaluate(a.ddsrl, "--controller", "lqr", "--env", env))
        sets = [x for s in a.set for x in ("--set", s)]
        train, fleet = [], []
        for seed in seeds:
            with tempfile.TemporaryDirectory() as tmp:
                if not a.no_train:
                    policy = os.path.join(tmp, "train.bin")
                    out = subprocess.run([a.ddsrl, "train", config, "--seed", str(seed), "--json", "--out", policy, *sets],
                                         capture_output=True, text=True, timeout=3600)
                    r = last_json(out.stdout)
                    if preset == "reaction_diffusion_ppo" and r:
                        r["gap_share"] = gap_share(a.ddsrl, policy, references)
                    if a.wide and r:
                        r["wide_mean"] = evaluate(a.ddsrl, policy, "--episodes", str(a.wide), "--seed", str(WIDE_SEED))
                    train.append(r)
                cmd = [a.ddsrl, "launch", config, "--actors", str(a.actors), "--run-dir", os.path.join(tmp, "run"),
                       "--json", "--set", f"seed={seed}", *sets]
                if a.qos:
                    cmd += ["--qos", a.qos]
                out = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
                r = last_json(out.stdout)
                try:
                    with open(os.path.join(tmp, "run", "summary.json")) as f:
                        processes = json.load(f)["processes"]
                    replay = processes["replay-0"]["counters"]
                    learner = processes["learner-0"]["counters"]
                    r["chunks"] = replay.get("chunks", 0)
                    r["stale_chunks_dropped"] = learner.get("stale_chunks_dropped", 0)
                except (OSError, KeyError, ValueError):
                    pass
                if preset == "reaction_diffusion_ppo" and r.get("policy"):
                    r["gap_share"] = gap_share(a.ddsrl, os.path.join(tmp, "run", "policy.bin"), references)
                if a.wide and r.get("policy"):
                    r["wide_mean"] = evaluate(a.ddsrl, os.path.join(tmp, "run", "policy.bin"), "--episodes", str(a.wide),
                                              "--seed", str(WIDE_SEED))
                fleet.append(r)
        if a.json:
            for r in train + fleet:
                print(json.dumps(r))

        def judged(r):
            return r.get("gap_share") if preset == "reaction_diffusion_ppo" else r.get("eval_mean")

        def cell(r, seconds):
            j = judged(r)
            shown = "failed" if j is None else (f"{100 * j:.1f}%" if preset == "reaction_diffusion_ppo" else f"{j:.1f}")
            # A fleet that met its target: the env steps its judged weights had (the run goes on
            # while the evaluation runs; ddsrl train stops at once).
            steps = r.get("evaluated_env_steps") if r.get("stop_reason") == "target_return" else None
            return f"{shown} / {steps or r.get('env_steps', 0)} / {r.get(seconds, 0):.1f}"

        def median(rows):
            vals = [judged(r) for r in rows if judged(r) is not None]
            if not vals:
                return ""
            m = statistics.median(vals)
            return f"{100 * m:.1f}%" if preset == "reaction_diffusion_ppo" else f"{m:.1f}"

        chunks = sum(r.get("chunks", 0) for r in fleet)
        dropped = sum(r.get("stale_chunks_dropped", 0) for r in fleet)
        used = f"{100 * (chunks - dropped) / chunks:.0f}%" if chunks else ""
        def wide(rows):
            vals = [r["wide_mean"] for r in rows if r.get("wide_mean") is not None]
            return f"{', '.join(f'{v:.1f}' for v in vals)} (median {statistics.median(vals):.1f})" if vals else "-"

        print(f"| {env} | {algo} | {budget // 1000}k | {target} | {', '.join(cell(r, 'wall_seconds') for r in train)} | "
              f"{median(train)} | {', '.join(cell(r, 'launch_seconds') for r in fleet)} | {median(fleet)} | {used} |" +
              (f" {wide(train)}; {wide(fleet)} |" if a.wide else ""), flush=True)


if __name__ == "__main__":
    main()
