"""Imitation learning through the fleet (`algorithm: imitation`), through the real `ddsrl` binary.

  test_dagger_fleet  CartDoublePole-v0 DAgger with the LQR expert labelling inside 2 actor
                     processes: the labelled chunks reach the learner through the replay's
                     queue, the learner's broadcast policy drives the actors after the first
                     round, and the fleet's evaluation reaches 950 steps of 1000 within 2000 labels
                     (collection episodes cut at 100 steps, imitation.episode_steps)
  test_bc_fleet      the same fleet with behaviour cloning: the expert drives every step; 950 too
  test_dagger_learner_sigkill  the learner SIGKILLed mid-run restarts from its snapshot with the
                     whole aggregate (every label taken before the kill is still in it) and the
                     run's final evaluation reaches 950

Each test runs in its own DDS domain and run name (conftest.py), waits on the launcher's exit
with a deadline, and leaves no process or /dev/shm file behind.

By hand: /usr/bin/python3 -m pytest tests/fleet/test_imitation.py --ddsrl build/ddsrl
"""
import json
import os
import re
import signal
import subprocess

import pytest

from conftest import learner_snapshots, policy_versions, read


def check_fleet(f, ddsrl, code, target=950):
    print(json.dumps(f.summary))
    assert code == 0, f"launch exits 0 (got {code}: {f.summary.get('reason')})"
    assert f.summary.get("algorithm") == "imitation" and f.summary.get("actors") == 2, f.summary
    # Reached before the budget of 2000 env steps (= labels) ran out: the stop rule's target.
    assert f.summary.get("target_reached") is True, f"evaluation {f.summary.get('eval_mean')} reaches {target}"
    assert f.summary.get("eval_mean", 0) >= target, f"evaluation {f.summary.get('eval_mean')}"
    replay = f.processes["replay-0"]["counters"]
    assert replay.get("rejected", 1) == 0, f"the replay rejected nothing: {replay}"
    assert set(replay.get("chunks_from", {})) == {"0", "1"}, f"both actors' labelled chunks reached the replay: {replay}"
    learner = f.processes["learner-0"]["counters"]
    # Every step the learner took from the queue joined the aggregate, labelled.
    assert learner.get("train/refused_labels") == 0, learner
    assert learner.get("train/samples") == learner.get("consumed_steps") > 0, learner
    # The saved policy balances on its own, as `ddsrl eval` judges any policy.
    evaluation = subprocess.run([ddsrl, "eval", os.path.join(f.dir, "policy.bin"), "--json"], capture_output=True,
                                text=True, timeout=60)
    assert evaluation.stdout.strip(), f"ddsrl eval of the saved policy printed nothing: {evaluation.stderr[-300:]}"
    again = json.loads(evaluation.stdout.strip().splitlines()[-1])
    assert again["eval_mean"] >= target, f"ddsrl eval of the saved policy: {again['eval_mean']}"
    return learner


@pytest.mark.timeout(60)
def test_dagger_fleet(launch, ddsrl):
    f = launch("dagger", "cart_double_pole_dagger_fleet.yaml")
    learner = check_fleet(f, ddsrl, f.finish(50))
    assert learner.get("updates", 0) >= 2, f"DAgger rounds after the expert's first: {learner}"
    for a in ("actor-0", "actor-1"):
        counters = f.processes[a]["counters"]
        # beta 0: after its first chunk, the learner's policy drove every step of the actor.
        assert counters.get("chunks", 0) >= 2 and counters.get("imitation/expert_fraction") == 0, counters


@pytest.mark.timeout(60)
def test_bc_fleet(launch, ddsrl):
    f = launch("bc", "cart_double_pole_dagger_fleet.yaml", "--set", "imitation.method=bc")
    check_fleet(f, ddsrl, f.finish(50))
    for a in ("actor-0", "actor-1"):
        counters = f.processes[a]["counters"]
        assert counters.get("imitation/expert_fraction") == 1, f"the expert drove every step: {counters}"






@pytest.mark.timeout(60)
def test_dagger_learner_sigkill(launch, wait_for):
    # A budget of 20000 labels (about 10 s here) with one evaluation at its end, which must
    # reach 950: the kill lands mid-run.
    f = launch("ilkill", "cart_double_pole_dagger_fleet.yaml", "--set", "fleet.snapshot_seconds=0.5",
               "--set", "eval.every=0", "--set", "stop.env_steps=20000")
    f.wait_ready()
    wait_for(lambda: max(policy_versions(f) or [0]) >= 5, 30, "version 5")
    written = max(learner_snapshots(f.dir) or [0])
    wait_for(lambda: max(learner_snapshots(f.dir) or [0]) > written, 20, "a learner snapshot after version 5")
    learner = f.pids((b"learner",))
    assert len(learner) == 1 and f.proc.poll() is None, "the run is going, with one learner"
    os.kill(learner[0], signal.SIGKILL)
    line = wait_for(lambda: [x for x in read(os.path.join(f.dir, "learner.log")).splitlines() if "] restored " in x],
                    30, "the restarted learner's restore")[0]
    restored_updates = int(re.search(r"(\d+) updates\)", line).group(1))
    assert restored_updates > 0, line
    code = f.finish(45)
    print(json.dumps(f.summary))
    assert code == 0, f"the run meets its target after the restart (exit {code}: {f.summary.get('reason')})"
    assert f.summary["restarts"]["learner"] == 1, f.summary["restarts"]
    assert f.summary.get("eval_mean", 0) >= 950, f.summary
    counters = f.processes["learner-0"]["counters"]
    assert counters["epoch"] == 1 and counters["updates"] > restored_updates, counters
    # The aggregate came back whole: it holds every label the learner ever took (those of the
    # restored updates and every one since), not only those after the restart.
    assert counters["train/samples"] == counters["consumed_steps"] == 100 * counters["updates"], counters
