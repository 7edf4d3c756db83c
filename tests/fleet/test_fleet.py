"""Multiprocess integration tests of the DDS fleet, through the real `ddsrl` binary.

Each test runs in its own DDS domain and partition, bounds its own time (its timeout mark;
ctest's TIMEOUT is a little above it), waits on conditions, never on a fixed sleep, and on the
way out, pass or fail, the `launch` fixture (conftest.py) kills whatever of its runs is left
and checks that nothing of them remains: no process, no abandoned Fast DDS file in /dev/shm.

  test_learn[ppo]    CartPole-v1 PPO fleet of 3 actors reaches 475 through DDS
  test_learn[dqn]    CartPole-v1 DQN fleet of 3 actors reaches 475 through DDS
  test_learn_sac     Pendulum-v1 SAC fleet of 4 actors reaches -160 in its 20k steps, box-checked actions
  test_isolation     two fleets at once on the same domain never see each other's data
  test_late_actor    an actor started late gets the current parameters at once and contributes
  test_sigkill       an actor killed with SIGKILL is restarted and the run still meets its rule
  test_sigint        SIGINT to the launcher ends every child within 5 s, no orphans
  test_multihost     the fleet discovers itself through a discovery server (multihost.xml)
  test_checkpoint    `ddsrl control checkpoint` reaches every process; learner and replay write theirs
  test_wrong_layout  an actor whose config builds another network refuses the run's parameters
  test_evaluation_off_the_loop  a dead actor is reaped, and SIGINT obeyed, during a long evaluation
  test_shared_statistics  an Acrobot PPO fleet with normalized observations (one set of statistics,
                     kept by the learner, broadcast with the weights) reaches -100
  test_best_effort_paced[dqn|ppo]  on the lossy best_effort.xml the replay paces the actors: the
                     run reaches 475 and the actors never run away from what the replay took in
  test_outside_stop  a stop Control from another participant: exit 3, and the summary says who

By hand: /usr/bin/python3 -m pytest tests/fleet/test_fleet.py::test_sigint --ddsrl build/ddsrl
"""
import json
import math
import os
import signal
import subprocess
import time

import pytest

from conftest import read


def first_line(path, needle):
    return next((line for line in read(path).splitlines() if needle in line), None)


@pytest.mark.timeout(300)
@pytest.mark.parametrize("algorithm", ["ppo", "dqn"])
def test_learn(launch, ddsrl, algorithm):
    f = launch("learn", f"cartpole_{algorithm}.yaml", "--actors", "3")
    code = f.finish(240)
    print(json.dumps(f.summary))
    assert code == 0, f"launch exits 0 (got {code}: {f.summary.get('reason')})"
    assert f.summary.get("target_reached") is True, f"evaluation {f.summary.get('eval_mean')} reaches 475"
    assert f.summary.get("actors") == 3, "three actors"
    replay = f.processes["replay-0"]["counters"]
    assert replay.get("rejected", 1) == 0, f"the replay rejected nothing: {replay}"
    assert set(replay.get("chunks_from", {})) == {"0", "1", "2"}, f"every actor's chunks reached the replay: {replay}"
    assert os.path.getsize(os.path.join(f.dir, "policy.bin")) > 0, "the final policy is in the run folder"
    evaluation = subprocess.run([ddsrl, "eval", os.path.join(f.dir, "policy.bin"), "--json"], capture_output=True,
                                text=True, timeout=120)
    assert evaluation.stdout.strip(), f"ddsrl eval of the saved policy printed nothing: {evaluation.stderr[-300:]}"
    again = json.loads(evaluation.stdout.strip().splitlines()[-1])
    assert again["eval_mean"] >= 400, f"ddsrl eval of the saved policy: {again['eval_mean']}"
    for log in ["replay.log", "learner.log", "actor-0.log", "actor-2.log", "metrics.csv", "config.yaml"]:
        assert os.path.exists(os.path.join(f.dir, log)), f"run folder has {log}"


@pytest.mark.timeout(300)
def test_learn_sac(launch, ddsrl):
    # The preset's own fleet (4 actors of one env each) to its 20k-step budget; seed 1's
    # evaluation episodes (the one-process run of this seed gets -132 there).
    f = launch("learn-sac", "pendulum_sac.yaml")
    code = f.finish(240)
    print(json.dumps(f.summary))
    assert code == 0, f"launch exits 0 (got {code}: {f.summary.get('reason')})"
    assert f.summary.get("actors") == 4, "four actors"
    assert f.summary.get("env_steps", 0) >= 20000, f"the whole budget: {f.summary.get('env_steps')}"
    assert f.summary.get("eval_mean", -1e9) >= -160, f"evaluation {f.summary.get('eval_mean')} reaches -160"
    replay = f.processes["replay-0"]["counters"]
    # Every continuous action was inside Pendulum's box [-2, 2] (the replay checks each one).
    assert replay.get("rejected", 1) == 0, f"the replay rejected nothing: {replay}"
    assert set(replay.get("chunks_from", {})) == {"0", "1", "2", "3"}, f"every actor's chunks arrived: {replay}"
    evaluation = subprocess.run([ddsrl, "eval", os.path.join(f.dir, "policy.bin"), "--json"], capture_output=True,
                                text=True, timeout=120)
    assert evaluation.stdout.strip(), f"ddsrl eval of the saved policy printed nothing: {evaluation.stderr[-300:]}"
    again = json.loads(evaluation.stdout.strip().splitlines()[-1])
    assert again["eval_mean"] >= -200, f"ddsrl eval of the saved policy: {again['eval_mean']}"


@pytest.mark.timeout(300)
def test_learn_ppo_sde(launch, ddsrl):
    # gSDE through the fleet: the learner's actor_critic_sde weights fit the actors' model (the
    # kind is part of the layout both sides check), the actors draw and hold the noise, and PPO
    # learns Pendulum in its 100k steps (a random policy scores about -1200; this setting got
    # -128 to -206 over 20 episodes on seeds 11-15 in one process).
    f = launch("learn-sde", "pendulum_ppo_100k.yaml", "--actors", "2", "--set", "policy.sde=true",
               "--set", "policy.sde_sample_freq=8", "--set", "policy.init_log_std=-0.5")
    code = f.finish(240)
    print(json.dumps(f.summary))
    assert code == 0, f"launch exits 0 (got {code}: {f.summary.get('reason')})"
    assert f.summary.get("env_steps", 0) >= 100000, f"the whole budget: {f.summary.get('env_steps')}"
    assert f.summary.get("eval_mean", -1e9) >= -400, f"evaluation {f.summary.get('eval_mean')} learned"
    policy = os.path.join(f.dir, "policy.bin")
    with open(policy, "rb") as file:
        assert b'"model":"actor_critic_sde"' in file.read(), "the saved policy is a gSDE actor-critic"
    evaluation = subprocess.run([ddsrl, "eval", policy, "--json"], capture_output=True, text=True, timeout=120)
    assert evaluation.stdout.strip(), f"ddsrl eval of the saved policy printed nothing: {evaluation.stderr[-300:]}"
    again = json.loads(evaluation.stdout.strip().splitlines()[-1])
    assert again["eval_mean"] >= -400, f"ddsrl eval of the saved policy: {again['eval_mean']}"


@pytest.mark.timeout(300)
def test_isolation(launch):
    # Same domain on purpose: only the partition keeps them apart.
    a = launch("iso-a", "cartpole_dqn.yaml", "--actors", "2", "--set", "seed=1")
    b = launch("iso-b", "cartpole_ppo.yaml", "--actors", "2", "--set", "seed=2")
    codes = [a.finish(240), b.finish(240)]
    for f, code in zip([a, b], codes):
        replay = f.processes["replay-0"]["counters"]
        assert code == 0, f"{f.run} exits 0 (got {code}: {f.summary.get('reason')})"
        # The other fleet's chunks would carry its run name (rejected as wrong_run) or sizes.
        assert replay.get("rejected", 1) == 0, f"{f.run}'s replay saw no foreign chunk: {replay}"
        assert set(replay.get("chunks_from", {})) <= {"0", "1"}, f"{f.run}'s replay heard only its two actors: {replay}"


@pytest.mark.timeout(180)
def test_late_actor(launch, ddsrl, domain, tmp_path, wait_for):
    # DQN with no target (eval.every 0) and a large budget: runs until we stop it.
    f = launch("late", "cartpole_dqn.yaml", "--actors", "2", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    f.wait_ready()
    wait_for(lambda: any(int(r["policy_version"]) >= 5 for r in f.metrics()), 60, "parameters version 5")
    log_path = os.path.join(tmp_path, "late-actor.log")
    with open(log_path, "w") as log:
        late = subprocess.Popen([ddsrl, "actor", os.path.join(f.dir, "config.yaml"), "--run", f.run, "--domain",
                                 str(domain), "--index", "7"], stdout=log, stderr=log)
    started = time.monotonic()
    try:
        line = wait_for(lambda: first_line(log_path, "parameters version"), 30, "the late actor's first parameters")
        got = time.monotonic() - started
        version = int(line.split("parameters version")[1].split()[0])
        assert version >= 5, f"the late actor's first parameters are current (version {version}), not the initial ones"
        assert got < 10, f"received {got:.2f} s after start, at once (transient-local)"
        # Its experience reaches the replay: the replay's counters, as the launcher's
        # status.json shows them each second.
        wait_for(lambda: f.status().get("replay-0", {}).get("counters", {}).get("chunks_from", {}).get("7", 0) >= 3,
                 30, "three chunks of the late actor in the replay")
        wait_for(lambda: "actor-7" in f.guests(), 30, "the launcher to hear the late actor")
    finally:
        f.proc.send_signal(signal.SIGINT)
        code = f.finish(30)
        late.wait(timeout=30)  # the launcher's stop command reaches it too: same run
        print(read(log_path).strip())
    assert late.returncode == 0, f"the late actor obeyed the run's stop command (exit {late.returncode})"
    chunks = f.processes["replay-0"]["counters"].get("chunks_from", {}).get("7", 0)
    assert chunks > 0, f"the replay accepted {chunks} chunks from the late actor"
    assert code == 130, f"launch reports the interruption (exit {code})"


@pytest.mark.timeout(300)
def test_sigkill(launch):
    # The first evaluation comes well after the kill (20k env steps; the kill is at "ready"),
    # and later ones give the run more than one chance at the target: one evaluation of the
    # final weights at a fixed budget missed 475 once in CI (468.95), PPO's last update not its best.
    f = launch("kill", "cartpole_ppo.yaml", "--actors", "3", "--set", "eval.every=20000",
               "--set", "stop.env_steps=300000")
    f.wait_ready()
    victims = f.pids((b"actor",))
    assert len(victims) == 3, f"three actor processes ({len(victims)})"
    os.kill(victims[0], signal.SIGKILL)
    # An actor stopped by hand (SIGTERM: it exits 0, as asked) is restarted too, and counted
    # once restarted (a fleet's own stop, which also ends actors with 0, is not).
    os.kill(victims[1], signal.SIGTERM)
    code = f.finish(240)
    print(json.dumps(f.summary))
    assert f.summary.get("actor_restarts", 0) >= 2, \
        f"the launcher restarted both actors ({f.summary.get('actor_restarts')})"
    assert "restarting" in f.stderr(), "and said so"
    assert "exited as asked to stop; counted if it restarts" in f.stderr(), f.stderr()[-1500:]
    assert code == 0, f"the run still meets its rule (exit {code}: {f.summary.get('reason')})"


@pytest.mark.timeout(120)
def test_sigint(launch, wait_for):
    f = launch("int", "cartpole_ppo.yaml", "--actors", "3", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    f.wait_ready()
    children = f.pids()
    assert len(children) == 5, f"replay, learner and three actors are running ({len(children)})"
    t0 = time.monotonic()
    f.proc.send_signal(signal.SIGINT)
    code = f.finish(30)
    took = time.monotonic() - t0
    wait_for(lambda: not f.pids(), 5, "no process of the run left")
    assert took < 5.0, f"launcher and every child ended {took:.2f} s after SIGINT"
    assert code == 130, f"exit status 130 for an interruption (got {code})"
    assert f.summary.get("reason") == "interrupted", f"the summary says interrupted: {f.summary}"


@pytest.mark.timeout(300)
def test_shared_statistics(launch, ddsrl):
    f = launch("stats", "acrobot_ppo.yaml", "--actors", "2")
    code = f.finish(280)
    print(json.dumps(f.summary))
    assert code == 0, f"launch exits 0 (got {code}: {f.summary.get('reason')})"
    assert f.summary.get("target_reached") is True, f"evaluation {f.summary.get('eval_mean')} reaches -100"
    learner = f.processes["learner-0"]["counters"]
    assert learner.get("rejected_bad_moments", 0) == 0, f"the learner merged every chunk's moments: {learner}"
    # The saved policy carries the learner's statistics and evaluates alike on its own.
    evaluation = subprocess.run([ddsrl, "eval", os.path.join(f.dir, "policy.bin"), "--json"], capture_output=True,
                                text=True, timeout=120)
    again = json.loads(evaluation.stdout.strip().splitlines()[-1])
    # Other episodes than the fleet's evaluation, so within noise of it: 3 standard errors (one
    # CI run evaluated -99.35 +- 46.6 and then -127.35); a policy without the learner's
    # observation statistics scores -500, the episode limit.
    se = f.summary["eval_std"] / math.sqrt(f.summary["eval_episodes"])
    bound = min(-120, f.summary["eval_mean"] - 3 * se)
    assert again["eval_mean"] >= bound, f"ddsrl eval of the saved policy: {again['eval_mean']} (bound {bound:.1f})"


@pytest.mark.timeout(300)
@pytest.mark.parametrize("algorithm", ["dqn", "ppo"])
def test_best_effort_paced(launch, source, algorithm):
    qos = os.path.join(source, "deploy", "qos", "best_effort.xml")
    f = launch("besteffort", f"cartpole_{algorithm}.yaml", "--actors", "3", "--qos", qos)
    code = f.finish(280)
    print(json.dumps(f.summary))
    assert code == 0, f"a fleet on best_effort.xml meets its rule (exit {code}: {f.summary.get('reason')})"
    assert f.summary.get("target_reached") is True, f"evaluation {f.summary.get('eval_mean')} reaches 475"
    taken, stepped = f.summary["replay_env_steps"], f.summary["env_steps"]
    # Each actor keeps at most its pacing window of chunks beyond what the replay took in (8 DQN
    # chunks of 16 steps, 1 PPO rollout of 32 steps x 2 envs), plus the chunk it is building and
    # what the lossy transport dropped; without pacing DQN actors ran to 470k steps/s here.
    slack = 3 * (9 * 16 if algorithm == "dqn" else 2 * 32 * 2)
    assert stepped <= 1.1 * taken + slack, f"actors took {stepped} env steps, the replay accepted {taken}"


@pytest.mark.timeout(180)
def test_evaluation_off_the_loop(launch, wait_for):
    # An evaluation that takes minutes (ReactionDiffusion-v0 always runs its 200 steps; 100,000
    # episodes), due from the first env step: while it runs, the launcher still reaps a killed
    # actor and obeys SIGINT at once, because the evaluation runs on a thread of its own. Its
    # loop sleeps at most 50 ms; the bounds below leave room for a loaded 2-core machine.
    f = launch("evalloop", "reaction_diffusion_ppo.yaml", "--actors", "2", "--set", "policy.normalize_obs=false",
               "--set", "eval.every=1", "--set", "eval.episodes=100000", "--set", "stop.target_return=0",
               "--set", "stop.env_steps=1000000000000")
    f.wait_ready()
    wait_for(lambda: f.evaluation().get("running"), 30, "the launcher to be evaluating")
    victim = f.pids((b"actor",))[0]
    os.kill(victim, signal.SIGKILL)
    t0 = time.monotonic()
    wait_for(lambda: "restarting" in f.stderr(), 10, "the launcher to notice the dead actor")
    noticed = time.monotonic() - t0
    assert noticed < 0.5, f"a dead actor was reaped {noticed:.3f} s after SIGKILL, during an evaluation"
    assert f.evaluation().get("running"), "and the evaluation is still running"
    t0 = time.monotonic()
    f.proc.send_signal(signal.SIGINT)
    wait_for(lambda: "interrupted" in f.stderr(), 10, "the launcher to obey SIGINT")
    obeyed = time.monotonic() - t0
    code = f.finish(30)
    took = time.monotonic() - t0
    print(f"during an evaluation: dead actor noticed after {noticed * 1000:.0f} ms, SIGINT obeyed after "
          f"{obeyed * 1000:.0f} ms, fleet gone after {took:.2f} s")
    assert obeyed < 0.5, f"SIGINT was obeyed {obeyed:.3f} s after it was sent, during an evaluation"
    assert took < 5.0, f"the fleet was gone {took:.2f} s after SIGINT"
    assert code == 130, f"exit status 130 for an interruption (got {code}: {f.summary.get('reason')})"


@pytest.mark.timeout(300)
def test_multihost(launch, discovery_server, source, tmp_path):
    # multihost.xml as a user would edit it: the discovery server's address (here loopback,
    # on a port of this test's own).
    text = read(os.path.join(source, "deploy", "qos", "multihost.xml"))
    assert "<port>11811</port>" in text, "multihost.xml names the discovery server's port"
    qos = os.path.join(tmp_path, "multihost.xml")
    with open(qos, "w") as f:
        f.write(text.replace("<port>11811</port>", f"<port>{discovery_server.port}</port>"))
    f = launch("multihost", "cartpole_ppo.yaml", "--actors", "2", "--qos", qos)
    code = f.finish(240)
    assert code == 0, f"a fleet on multihost.xml meets its rule (exit {code}: {f.summary.get('reason')})"
    assert f.summary.get("target_reached") is True, f"and reaches the target: {f.summary}"


@pytest.mark.timeout(180)
def test_checkpoint(launch, ddsrl, domain, tmp_path, wait_for):
    f = launch("ckpt", "cartpole_dqn.yaml", "--actors", "2", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    f.wait_ready()
    wait_for(lambda: any(int(r["policy_version"]) >= 3 for r in f.metrics()), 60, "parameters version 3")
    # Remote commands write only inside the run folder: --path is relative to RUN/checkpoints.
    path = os.path.join(f.dir, "checkpoints", "ck")
    # --expect counts the launcher among the listeners (as for stop); it writes nothing.
    r = subprocess.run([ddsrl, "control", "checkpoint", "--path", "ck", "--run", f.run, "--domain", str(domain),
                        "--expect", "5"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, \
        f"ddsrl control delivered the command to launcher, replay, learner and 2 actors: {r.stdout}{r.stderr}"
    assert "checkpoint delivered to 5 processes" in r.stdout, r.stdout
    assert r.stdout.count(": written") == 4, f"and the four others reported it written: {r.stdout}"
    wait_for(lambda: os.path.exists(path) and os.path.exists(path + ".replay.table"), 30, "both checkpoint files")
    # The learner's checkpoint is a policy file; the replay's a table checkpoint with items.
    wait_for(lambda: os.path.getsize(path + ".replay.table") > 1000, 30, "the replay's table on disk")
    ev = subprocess.run([ddsrl, "eval", path, "--episodes", "3", "--json"], capture_output=True, text=True, timeout=60)
    assert ev.returncode == 0, f"the learner's checkpoint evaluates: {ev.stderr[-200:]}"
    f.proc.send_signal(signal.SIGINT)
    code = f.finish(30)
    assert code == 130, f"the fleet kept running until interrupted (exit {code}: {f.summary.get('reason')})"
    assert f.processes["learner-0"]["restarts"] == 0 and f.processes["replay-0"]["restarts"] == 0, \
        f"checkpointing stopped nothing: {f.processes}"


@pytest.mark.timeout(120)
def test_wrong_layout(launch, ddsrl, domain, tmp_path, wait_for):
    f = launch("layout", "cartpole_dqn.yaml", "--actors", "1", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    f.wait_ready()
    log_path = os.path.join(tmp_path, "odd-actor.log")
    with open(log_path, "w") as log:
        odd = subprocess.Popen([ddsrl, "actor", os.path.join(f.dir, "config.yaml"), "--set", "policy.hidden=[32]",
                                "--run", f.run, "--domain", str(domain), "--index", "9"], stdout=log, stderr=log)
    try:
        line = wait_for(lambda: first_line(log_path, "refused parameters"), 30, "the refusal in the odd actor's log")
        print(line.strip())
        assert "does not match" in line and "q 4-32-2" in line, f"the refusal names both layouts: {line}"
        assert odd.poll() is None, "the odd actor keeps running (and waiting)"
        # The launcher has discovered it (its heartbeats arrive) before the run is stopped.
        wait_for(lambda: "actor-9" in f.guests(), 30, "the launcher to hear the odd actor")
        assert f.guests()["actor-9"]["state"] == "starting", \
            f"it reports that it is still waiting for weights: {f.guests()['actor-9']}"
    finally:
        f.proc.send_signal(signal.SIGINT)
        f.finish(30)
        odd.wait(timeout=30)
    assert "9" not in f.processes["replay-0"]["counters"].get("chunks_from", {}), \
        "it published no experience with weights it does not have"


@pytest.mark.timeout(150)
def test_outside_stop(launch, ddsrl, domain, wait_for):
    f = launch("outside", "cartpole_dqn.yaml", "--actors", "2", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    f.wait_ready()
    wait_for(lambda: any(int(r["policy_version"] or 0) >= 3 for r in f.metrics()), 60, "parameters version 3")
    r = subprocess.run([ddsrl, "control", "stop", "--run", f.run, "--domain", str(domain), "--expect", "5"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, f"the stop reached the launcher, replay, learner and 2 actors: {r.stdout}{r.stderr}"
    # Counted before the stopped processes left (they unmatch once they acknowledged).
    assert f"stop delivered to 5 processes of run {f.run}" in r.stdout, r.stdout
    code = f.finish(60)
    print(json.dumps(f.summary))
    assert code == 3, f"a stop from outside has its own exit status, 3 (got {code}: {f.summary.get('reason')})"
    by = f.summary.get("stopped_by") or {}
    assert by.get("role") == "control" and by.get("index") == 0 and by.get("incarnation", 0) > 0, \
        f"the summary names who stopped the run (role, index, incarnation): {by}"
    assert f.summary["stop_reason"] == "stopped" and "failed" not in f.stderr(), \
        f"a learner that exits 0 on request is not a failure: {f.summary['reason']}"
    assert "control-0" in f.summary["reason"], f.summary["reason"]
    # Actors the stop ended exit 0 as the launcher hears it: none is counted as restarted.
    assert f.summary["actor_restarts"] == 0, f"a stop is no restart: {f.summary['actor_restarts']}"
    assert f.summary["eval_mean"] is not None, "the final weights were evaluated: no NaN in the summary"
    # The processes' own last words say who stopped them, in their logs and their last Status.
    learner_log = read(os.path.join(f.dir, "learner.log"))
    assert "stopping: a stop Control from control-0" in learner_log, learner_log[-500:]
    assert f.processes["learner-0"]["counters"]["stop"]["from"]["control"]["incarnation"] == by["incarnation"]


def heard_keys(ddsrl, domain, run):
    """The role-index keys `ddsrl top --once` hears of `run` in 3 s."""
    p = subprocess.run([ddsrl, "top", "--once", "--json", "--seconds", "3", "--domain", str(domain), "--run", run],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, f"ddsrl top: {p.stderr}"
    snapshot = json.loads(p.stdout.strip().splitlines()[-1])
    return {f"{q['role']}-{q['index']}" for r in snapshot.get("runs", []) for q in r.get("processes", [])}


@pytest.mark.timeout(240)
def test_a_run_ending_leaves_a_live_runs_ports(launch, ddsrl, domain):
    """A listener that ended (a `top`) leaves its shared-memory port file, which a live fleet's
    processes keep mapped to write to. A run ending on the same domain removes the domain's
    abandoned port files: not those, or the fleet writes into an unlinked file for good and
    every later `top` or `control` given that participant id goes unheard (launcher/shm_cleanup.hpp)."""
    f = launch("live", "cartpole_dqn.yaml", "--actors", "2", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    f.wait_ready()
    everyone = {"launcher-0", "replay-0", "learner-0", "actor-0", "actor-1"}
    for _ in range(2):  # listeners that end, their ports mapped by the fleet's processes
        assert heard_keys(ddsrl, domain, f.run) == everyone
    g = launch("ends", "cartpole_dqn.yaml", "--actors", "1", "--set", "eval.every=0", "--set", "stop.env_steps=2000")
    code = g.finish(150)
    # Its final evaluation may even reach the target (CI once saw DQN score 500 at 2,368 steps).
    assert code in (0, 2) and g.summary.get("stop_reason") == "env_steps", \
        f"the short run on the same domain ran to its budget (exit {code}: {g.summary.get('reason')})"
    assert f.proc.poll() is None, f"the live run goes on: {f.stderr()[-500:]}"
    for _ in range(2):
        assert heard_keys(ddsrl, domain, f.run) == everyone, "a later top hears the live run"
    r = subprocess.run([ddsrl, "control", "stop", "--run", f.run, "--domain", str(domain), "--expect", "5"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, f"a later control reaches the live run: {r.stdout}{r.stderr}"
    assert f.finish(60) == 3
