#!/usr/bin/env python3
"""Trains a preset with `ddsrl train --json` on a fixed seed and checks the deterministic
evaluation reaches a threshold; then checks the saved policy evaluates alike with `ddsrl eval`.

Usage: learning_test.py DDSRL CONFIG SEED THRESHOLD [--set key=value ...]
"""
import json
import os
import subprocess
import sys
import tempfile

ddsrl, config, seed, threshold = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
extra = sys.argv[5:]
with tempfile.TemporaryDirectory() as tmp:
    policy = os.path.join(tmp, "policy.bin")
    run = subprocess.run([ddsrl, "train", config, "--seed", seed, "--json", "--out", policy] + extra,
                         capture_output=True, text=True, timeout=600)
    if run.returncode != 0:
        print(run.stderr)
        sys.exit(f"ddsrl train exited {run.returncode}")
    summary = json.loads(run.stdout.strip().splitlines()[-1])
    print(json.dumps(summary))
    ok = summary["eval_mean"] >= threshold
    evaluation = subprocess.run([ddsrl, "eval", policy, "--episodes", "20", "--json"],
                                capture_output=True, text=True, timeout=600)
    if evaluation.returncode != 0:
        print(evaluation.stderr)
        sys.exit("ddsrl eval failed")
    again = json.loads(evaluation.stdout.strip().splitlines()[-1])
    print(json.dumps(again))
    ok = ok and again["eval_mean"] >= threshold
print("1 passed, 0 failed" if ok else "0 passed, 1 failed")
sys.exit(0 if ok else 1)
