#!/usr/bin/env python3
"""The ddsrl command line as a user meets it: exit codes and messages for bad input."""
import json
import subprocess
import sys

ddsrl = sys.argv[1]
failures = []


def run(args, stdin=""):
    return subprocess.run([ddsrl] + args, input=stdin, capture_output=True, text=True, timeout=60)


def expect(cond, what):
    if not cond:
        failures.append(what)


r = run(["env", "bench", "--env", "NoSuch-v0", "--seconds", "0.01"])
expect(r.returncode != 0, "bench with an unknown id exits non-zero")
expect("CartPole-v1" in r.stderr, f"the unknown-id error lists the valid ids: {r.stderr!r}")

r = run(["env", "bench", "--env", "ReactionDiffusion-v0", "--set", "n=-5", "--seconds", "0.01"])
expect(r.returncode != 0 and "n=-5" in r.stderr, f"a bad option is named: {r.stderr!r}")

r = run(["env", "bench", "--envs", "0"])
expect(r.returncode != 0, "--envs 0 is refused")

r = run(["env", "trace"], stdin='{"env": "CartPole-v1", "state": [0,0,0,0], "actions": [5]}\n')
expect(r.returncode != 0, "trace exits non-zero on a bad line")
expect("line 1" in r.stderr, f"trace names the line: {r.stderr!r}")

r = run(["env", "bench", "--env", "CartPole-v1", "--envs", "4", "--seconds", "0.05", "--repeats", "1", "--json"])
expect(r.returncode == 0, f"bench runs: {r.stderr!r}")
last = json.loads(r.stdout.strip().splitlines()[-1])
expect(last["env"] == "CartPole-v1" and last["steps_per_second"] > 0, f"bench --json: {last}")

r = run(["env", "list"])
expect(r.returncode == 0 and "ReactionDiffusion-v0" in r.stdout, "env list")

import os
import tempfile
with tempfile.TemporaryDirectory() as tmp:
    bad = os.path.join(tmp, "bad.yaml")
    with open(bad, "w") as f:
        f.write("env: CartPole-v1\nalgorithm: ppo\nppo:\n  epochs: many\n")
    r = run(["train", bad])
    expect(r.returncode != 0 and f"{bad}:4: ppo.epochs: expected an integer" in r.stderr,
           f"a config error names file, line and key: {r.stderr!r}")
    with open(bad, "w") as f:
        f.write("env: CartPole-v1\nalgorithm: ppo\nppo:\n  epochz: 3\n")
    r = run(["train", bad])
    expect(r.returncode != 0 and "ppo.epochz: unknown key" in r.stderr and "epochs" in r.stderr,
           f"an unknown key is named with the valid ones: {r.stderr!r}")
    with open(bad, "w") as f:
        f.write("env: Pendulum-v1\nalgorithm: dqn\n")
    r = run(["train", bad])
    expect(r.returncode != 0 and "discrete action space" in r.stderr, f"dqn on a box is refused: {r.stderr!r}")
    r = run(["eval", bad])
    expect(r.returncode != 0 and "not a ddsrl checkpoint" in r.stderr, f"eval of a non-checkpoint: {r.stderr!r}")

# The fleet's QoS files: one that does not load, or lacks a profile, is an error naming the
# file and the profile; nothing is started.
source = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
preset = os.path.join(source, "deploy", "configs", "cartpole_ppo.yaml")
with tempfile.TemporaryDirectory() as tmp:
    with open(os.path.join(source, "deploy", "qos", "default.xml")) as f:
        text = f.read()
    lacking = os.path.join(tmp, "lacking.xml")
    with open(lacking, "w") as f:
        f.write(text.replace('profile_name="ddsrl.parameters.reader"', 'profile_name="renamed.parameters.reader"'))
    for role in (["replay", preset, "--domain", "231"], ["launch", preset, "--run-dir", os.path.join(tmp, "run")],
                 ["bench", "transport", "--seconds", "0.1"]):
        r = run(role + ["--qos", lacking])
        expect(r.returncode != 0 and lacking in r.stderr and "ddsrl.parameters.reader" in r.stderr,
               f"{role[0]} names the file and the missing profile: {r.stderr[-300:]!r}")
    broken = os.path.join(tmp, "broken.xml")
    with open(broken, "w") as f:
        f.write(text[: len(text) // 2])
    r = run(["actor", preset, "--qos", broken, "--domain", "231"])
    expect(r.returncode != 0 and broken in r.stderr, f"an XML file that does not load is named: {r.stderr[-300:]!r}")
    normalized = os.path.join(tmp, "normalized.yaml")
    with open(normalized, "w") as f:
        f.write("env: CartPole-v1\nalgorithm: ppo\npolicy:\n  normalize_obs: true\n")
    r = run(["launch", normalized, "--run-dir", os.path.join(tmp, "run2")])
    expect(r.returncode != 0 and "normalize_obs" in r.stderr, f"the fleet refuses what it cannot run: {r.stderr!r}")

r = run(["no-such-command"])
expect(r.returncode != 0, "an unknown subcommand exits non-zero")

for f in failures:
    print("FAILED:", f)
print("cli checks failed" if failures else "cli checks passed")
sys.exit(1 if failures else 0)
