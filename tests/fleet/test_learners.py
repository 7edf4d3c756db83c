"""Data-parallel learners (`fleet.learners`, learner/node/learner_group.hpp): L learner processes
train one model, each on its own part of every batch, their gradients combined over DDS at every
update, the lowest-index learner publishing.

  test_learners_dqn     CartPole DQN, 4 actors, 2 learners: reaches 475; learner 1 joined with
                        learner 0's state; both made the same updates (one group, the same
                        rounds, nobody dropped or left out); the replay answered each learner on
                        its own topic; only learner 0 published
  test_learners_ppo     CartPole PPO, 2 learners: reaches 475; learner k trained on the rollouts
                        of actors k and k + 2 (its own queue at the replay)
  test_learners_with_shards  the same through 2 replay shards: each shard answered both
                        learners' parts of their batches
  test_learner_killed   the coordinator (learner 0) of two DQN learners SIGKILLed mid-run: its
                        restart joins again with the group's state, versions keep rising, 475
  test_learner_killed_ppo  the same with PPO: the restart, coordinating again, publishes at once
                        and the actors collect again the rollouts the dead life took; 475
  test_learner_stalled  the coordinator SIGSTOPped: learner 1 drops it after the peer timeout,
                        takes over and publishes versions past it; the launcher kills the stalled
                        process, whose restart joins; 475
  test_learners_refused a2c, a batch or minibatch that does not split, actors that do not split,
                        more than 8, and (not yet
                        supported) observation or reward normalization: refused before anything
                        starts, naming the keys
  test_learners_actor_stalled  PPO, actor-1 SIGSTOPped until the launcher restarts it: learner 1,
                        short of its rollouts, is waited for (its heartbeats come), not dropped;
                        nobody restarts; 475
  test_learners_secured a secured PPO fleet of 2 learners: one group, 475
  test_learners_secured_dqn  a secured DQN group of 2 learners reaches 475

Each test has its own domain and partition (tests/fleet/conftest.py) and waits on conditions
with deadlines. By hand:
  /usr/bin/python3 -m pytest tests/fleet/test_learners.py --ddsrl build/ddsrl
"""
import json
import os
import signal
import subprocess

import pytest

from conftest import policy_versions


def check_group(f, learners=2):
    """Every learner ran as a member of one group with nobody dropped or left out; their counters."""
    out = []
    for k in range(learners):
        key = f"learner-{k}"
        assert key in f.processes, f"{key} ran: {sorted(f.processes)}"
        c = f.processes[key]["counters"]
        g = c.get("group", {})
        assert g.get("members") == learners, f"{key} ended in a group of {learners}: {g}"
        assert g.get("left_out", 1) == 0, f"{key}: no member's weights ever differed: {g}"
        assert c.get("updates", 0) > 0, f"{key} trained: {c}"
        out.append(c)
    # One group: the members combined at the same rounds (they stop at slightly different points).
    rounds = [c["group"]["round"] for c in out]
    assert max(rounds) - min(rounds) <= 0.05 * max(rounds) + 20, f"the members' rounds {rounds}"
    assert f"learner-{learners}" not in f.processes, "no learner beyond the configured ones"
    return out


def learn_with_learners(launch, name, config, *extra):
    f = launch(name, config, "--actors", "4", "--set", "fleet.learners=2", *extra)
    code = f.finish(240)
    print(json.dumps(f.summary))
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the fleet of 2 learners reaches 475 (exit {code}: {f.summary.get('reason')}, eval {f.summary.get('eval_mean')})"
    return f


def logs(f, name):
    return open(os.path.join(f.dir, name)).read()


@pytest.mark.timeout(300)
def test_learners_dqn(launch):
    f = learn_with_learners(launch, "learners-dqn", "cartpole_dqn.yaml")
    l0, l1 = check_group(f)
    assert l0["group"]["dropped"] == 0 and l1["group"]["dropped"] == 0, (l0["group"], l1["group"])
    assert l0["group"]["joins_served"] == 1, "learner 0 formed the group and let learner 1 in"
    assert "joined the group of 2 learners" in logs(f, "learner-1.log")
    assert "forms one" in logs(f, "learner.log")
    replay = f.processes["replay-0"]["counters"]
    per = replay.get("learner", {})
    for k in ("0", "1"):
        assert per.get(k, {}).get("requests_served", 0) > 100, f"the replay answered learner {k} on its own topic: {per}"
    assert replay.get("rejected_request_unknown_learner", 0) == 0, replay
    # Each drew half of every batch: the replay's samples are the group's updates x the whole batch.
    updates = l0["updates"]
    samples = replay["table_replay"]["samples"]
    assert abs(samples - 64 * updates) <= 64 * (updates * 0.05 + 50), \
        f"{samples} samples for {updates} updates of 2 x 32 transitions"


@pytest.mark.timeout(300)
def test_learners_ppo(launch):
    f = learn_with_learners(launch, "learners-ppo", "cartpole_ppo.yaml")
    l0, l1 = check_group(f)
    replay = f.processes["replay-0"]["counters"]
    per = replay.get("learner", {})
    served = [per.get(k, {}).get("requests_served", 0) for k in ("0", "1")]
    # Every update takes one rollout of each of its 2 actors: both learners as many.
    assert min(served) > 0 and abs(served[0] - served[1]) <= 8, f"each learner was served its own actors' rollouts: {per}"
    # Each update counts the whole group's rollouts: 4 actors x 2 envs x 32 steps.
    assert l0["consumed_steps"] == 256 * l0["updates"] and l1["consumed_steps"] == 256 * l1["updates"], (l0, l1)


@pytest.mark.timeout(300)
def test_learners_with_shards(launch):
    f = learn_with_learners(launch, "learners-shards", "cartpole_dqn.yaml", "--set", "fleet.replay_shards=2")
    l0, l1 = check_group(f)
    for r in (0, 1):
        per = f.processes[f"replay-{r}"]["counters"].get("learner", {})
        for k in ("0", "1"):
            assert per.get(k, {}).get("requests_served", 0) > 100, f"shard {r} answered learner {k}'s parts: {per}"
    for c in (l0, l1):
        sizes = c.get("shard_size", {})
        assert sizes.get("0", 0) > 0 and sizes.get("1", 0) > 0, f"each learner heard both shards' sizes: {c}"


def learner_pid(f, k):
    pids = [p for p in f.pids((b"learner",)) if f"--index\x00{k}\x00".encode() in open(f"/proc/{p}/cmdline", "rb").read()]
    assert len(pids) == 1, f"one process of learner {k}: {pids}"
    return pids[0]


def long_group(launch, name, wait_for, config="cartpole_dqn.yaml", updates=2000):
    """A 2-learner fleet that evaluates only from 20 k (DQN) or 40 k (PPO) env steps on: there is
    time to hurt it before it could stop; returned once the group made `updates` updates."""
    after = "20000" if "dqn" in config else "40000"
    f = launch(name, config, "--actors", "4", "--set", "fleet.learners=2",
               "--set", f"eval.after={after}", "--set", "eval.every=5000", "--set", "eval.episodes=10",
               "--set", "stop.env_steps=300000")
    f.wait_ready()

    def learner(k):
        return f.status().get(f"learner-{k}", {}).get("counters", {})

    wait_for(lambda: learner(0).get("updates", 0) >= updates and learner(1).get("group", {}).get("members") == 2, 120,
             f"the group of 2 learners to make {updates} updates")
    return f, learner


def long_dqn_group(launch, name, wait_for):
    return long_group(launch, name, wait_for)


def finish_after_loss(f, before):
    code = f.finish(300)
    print(json.dumps(f.summary))
    assert f.summary.get("restarts", {}).get("learner") == 1, f"one learner restart: {f.summary.get('restarts')}"
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the run reaches 475 after losing a learner (exit {code}: {f.summary.get('reason')})"
    assert "joined the group of" in logs(f, "learner.log"), "the restarted learner 0 joined with the group's state"
    check_group(f)
    assert f.summary["policy_version"] > before + 100, \
        f"versions rose well past {before}, the newest at the loss: {f.summary['policy_version']}"


@pytest.mark.timeout(330)
def test_learner_killed(launch, wait_for):
    # Its restart (a second later) says hello before the peer timeout: learner 1 lets the new
    # life in at once, in place of the dead one.
    f, learner = long_dqn_group(launch, "learner-kill", wait_for)
    before = max(policy_versions(f) or [0])
    os.kill(learner_pid(f, 0), signal.SIGKILL)
    wait_for(lambda: "joined the group of" in logs(f, "learner.log"), 60, "the restarted learner 0 to join the group")
    finish_after_loss(f, before)
    assert f.processes["learner-1"]["counters"]["group"]["dropped"] >= 1, "learner 1 dropped the dead life"


@pytest.mark.timeout(360)
def test_learner_killed_ppo(launch, wait_for):
    # On-policy: the actors wait for a version after each rollout. The coordinator's restart
    # joins with learner 1's state and, the lowest index, coordinates again: it publishes at once
    # (its new writer holds nothing: a restarted actor would have no weights), and the rollouts
    # the dead life had taken are collected again by their actors (no version for 10 s).
    f, learner = long_group(launch, "learner-kill-ppo", wait_for, "cartpole_ppo.yaml", updates=3)
    before = max(policy_versions(f) or [0])
    os.kill(learner_pid(f, 0), signal.SIGKILL)
    wait_for(lambda: "joined the group of" in logs(f, "learner.log"), 60, "the restarted learner 0 to join the group")
    code = f.finish(300)
    print(json.dumps(f.summary))
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the PPO run reaches 475 after losing its coordinator (exit {code}: {f.summary.get('reason')})"
    check_group(f)
    assert "coordinating the group of learners from version" in logs(f, "learner.log") + logs(f, "learner-1.log"), \
        "the new coordinator (learner 1 on the takeover, or learner 0's restart on joining) published at once"
    assert f.summary["policy_version"] > before + 10, \
        f"versions rose past {before}, the newest at the loss: {f.summary['policy_version']}"


@pytest.mark.timeout(330)
def test_learner_stalled(launch, wait_for):
    # Learner 0 (the coordinator) stops answering: after the peer timeout learner 1 drops it,
    # coordinates and publishes; the launcher kills the stalled process and its restart joins.
    f, learner = long_dqn_group(launch, "learner-stall", wait_for)
    before = max(policy_versions(f) or [0])
    os.kill(learner_pid(f, 0), signal.SIGSTOP)
    wait_for(lambda: learner(1).get("group", {}).get("coordinator") == 1, 60, "learner 1 to take over")
    taken_over_at = learner(1).get("version", 0)
    wait_for(lambda: f.status().get("learner-1", {}).get("policy_version", 0) > taken_over_at + 20, 60,
             "learner 1 to publish versions past the takeover")
    wait_for(lambda: "joined the group of" in logs(f, "learner.log"), 90, "the stalled learner's restart to join")
    finish_after_loss(f, before)
    assert "coordinating the group of learners" in logs(f, "learner-1.log")
    assert f.summary.get("stalls", 0) >= 1, f"the launcher killed the stalled learner: {f.summary.get('stalls')}"


@pytest.mark.parametrize("config,settings,message", [
    ("cartpole_a2c.yaml", ["fleet.learners=2"], "fleet.learners 2 with algorithm a2c"),
    ("cartpole_dqn.yaml", ["fleet.learners=3"], "dqn.batch_size 64 is not a multiple of fleet.learners 3"),
    ("cartpole_ppo.yaml", ["fleet.learners=2", "ppo.minibatch_size=255"], "ppo.minibatch_size 255 is not a multiple"),
    ("cartpole_ppo.yaml", ["fleet.learners=4", "fleet.actors=6"], "fleet.actors 6 is not a multiple of fleet.learners 4"),
    ("cartpole_dqn.yaml", ["fleet.learners=9"], "learners"),
    ("cartpole_ppo.yaml", ["fleet.learners=2", "policy.normalize_obs=true"], "policy.normalize_obs or policy.normalize_reward"),
], ids=["a2c", "batch", "minibatch", "actors", "too_many", "normalize"])
def test_learners_refused(ddsrl, configs, tmp_path, domain, config, settings, message):
    sets = [a for s in settings for a in ("--set", s)]
    out = subprocess.run([ddsrl, "launch", os.path.join(configs, config), *sets,
                          "--run-dir", str(tmp_path / "r"), "--domain", str(domain)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0, "refused"
    assert message in out.stderr, out.stderr
    assert not os.path.exists(tmp_path / "r" / "learner.log"), "nothing started"


@pytest.mark.timeout(360)
def test_learners_actor_stalled(launch, wait_for):
    """Learner 1 of two PPO learners trains on actors 1 and 3: actor-1 SIGSTOPped leaves it without
    a rollout until the launcher's stall bound (10 s) kills and restarts the actor, while learner 0
    waits in the round. A member alive (heartbeats) but waiting for its data is waited for, as one
    learner waits for its actors; nobody is dropped, the group goes on as one and learns."""
    f = launch("learners-actor-stall", "cartpole_ppo.yaml", "--actors", "4", "--set", "fleet.learners=2",
               "--set", "eval.after=40000", "--set", "stop.env_steps=300000")
    f.wait_ready()
    learner = lambda k: f.status().get(f"learner-{k}", {}).get("counters", {})
    wait_for(lambda: learner(0).get("updates", 0) >= 3 and learner(1).get("group", {}).get("members") == 2, 120,
             "the group of 2 PPO learners to make 3 updates")
    actor = [p for p in f.pids((b"actor",)) if b"--index\x001\x00" in open(f"/proc/{p}/cmdline", "rb").read()]
    assert len(actor) == 1, f"one process of actor 1: {actor}"
    os.kill(actor[0], signal.SIGSTOP)
    code = f.finish(300)
    print(json.dumps(f.summary))
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the group learns past the stall (exit {code}: {f.summary.get('reason')}, eval {f.summary.get('eval_mean')})"
    assert f.summary.get("stalls", 0) >= 1 and f.summary["restarts"]["actor"] >= 1, \
        f"the launcher killed and restarted the stalled actor: {f.summary.get('stalls')} {f.summary['restarts']}"
    assert f.summary["restarts"]["learner"] == 0, f"no learner restarted: {f.summary['restarts']}"
    check_group(f)
    g0 = f.processes["learner-0"]["counters"]["group"]
    assert g0["wait_ms"] > 5000, f"learner 0 waited in rounds longer than the 5 s peer timeout: {g0}"
    for k in range(2):
        g = f.processes[f"learner-{k}"]["counters"]["group"]
        assert g["dropped"] == 0, f"learner-{k} dropped a living member waiting for its rollouts: {g}"
    text = logs(f, "learner.log") + logs(f, "learner-1.log")
    assert "left the group" not in text and "leaves its group" not in text, "the group stayed one"


@pytest.mark.timeout(360)
def test_learners_secured(launch, ddsrl, tmp_path):
    """A secured CartPole PPO fleet of 2 learners (DDS Security on every topic, the group's too)
    trains as one group and reaches 475. It trains at least to 40 k env steps, so the group's rounds
    run under security for a while after both joined (a handshake stall, README "Security", can
    delay a process's start by 8 s)."""
    keys = tmp_path / "keys"
    init = subprocess.run([ddsrl, "security", "init", str(keys)], capture_output=True, text=True, timeout=120)
    assert init.returncode == 0, init.stderr
    f = learn_with_learners(launch, "learners-secured", "cartpole_ppo.yaml", "--security", str(keys),
                            "--set", "eval.after=40000", "--set", "stop.env_steps=300000")
    l0, l1 = check_group(f)
    assert l0["group"]["round"] > 1000 and "joined the group of" in logs(f, "learner-1.log"), \
        f"learner 1 joined and the group made rounds: {l0['group']}"


@pytest.mark.timeout(360)
def test_learners_secured_dqn(launch, ddsrl, tmp_path):
    """A secured CartPole DQN fleet of 2 learners trains as one group and reaches 475 (refused
    until 2026-12-22, after one such group stopped for good: README, Data-parallel learners;
    31 runs since, none did, and a learner left without replies 45 s now makes its replay
    endpoints anew, test fleet_replay_silent_reconnect)."""
    keys = tmp_path / "keys"
    init = subprocess.run([ddsrl, "security", "init", str(keys)], capture_output=True, text=True, timeout=120)
    assert init.returncode == 0, init.stderr
    f = learn_with_learners(launch, "learners-secured-dqn", "cartpole_dqn.yaml", "--security", str(keys))
    l0, l1 = check_group(f)
    assert l0["group"]["round"] > 500 and "joined the group of" in logs(f, "learner-1.log"), \
        f"learner 1 joined and the group made rounds: {l0['group']}"
