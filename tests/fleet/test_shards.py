"""Replay shards (`fleet.replay_shards`, core/replay_shards.hpp): R replay processes, actor i's
experience on shard i mod R's own topics, the learner drawing every batch from all shards in
proportion to their sizes.

  test_sharded_dqn      CartPole DQN, 4 actors, 2 shards: reaches 475; each shard took the chunks
                        of its own actors only (0, 2 | 1, 3), holds data and was sampled from;
                        the learner saw both shards' sizes; nothing rejected
  test_sharded_ppo      CartPole PPO through two shards' queues: reaches 475, both queues fed
  test_shard_sigkill    one shard of a DQN fleet SIGKILLed mid-run: restarted from its snapshot,
                        its own actors resend what it lacks, nothing lost, the other shard never
                        restarted, 475 reached
  test_too_many_shards  more shards than actors, a batch smaller than the shards or larger than
                        a shard's share of the buffer: refused before anything starts, naming the keys

Each test has its own domain and partition (tests/fleet/conftest.py) and waits on conditions
with deadlines. By hand:
  /usr/bin/python3 -m pytest tests/fleet/test_shards.py --ddsrl build/ddsrl
"""
import json
import os
import signal
import subprocess

import pytest


def check_shards(f, shards, actors, queue=False):
    """Each shard heard exactly its own actors and holds data (a queue: served it); returns the
    shards' counters."""
    out = []
    for r in range(shards):
        key = f"replay-{r}"
        assert key in f.processes, f"{key} ran: {sorted(f.processes)}"
        c = f.processes[key]["counters"]
        mine = {str(a) for a in range(actors) if a % shards == r}
        assert set(c.get("chunks_from", {})) == mine, f"{key} took the chunks of actors {sorted(mine)} only: {c}"
        assert c.get("rejected", 1) == 0, f"{key} rejected nothing: {c}"
        if queue:  # an on-policy queue is emptied by every update
            assert c.get("steps", 0) > 0 and c.get("requests_served", 0) > 0, f"{key} served its chunks: {c}"
        else:
            assert c.get("steps", 0) > 0 and c.get("size", 0) > 0, f"{key} holds data: {c}"
        out.append(c)
    assert f"replay-{shards}" not in f.processes, "no shard beyond the configured ones"
    return out


def learn_sharded(launch, name, config, queue=False):
    """A 4-actor fleet of `config` through 2 shards to its target; the shards' and the learner's counters."""
    f = launch(name, config, "--actors", "4", "--set", "fleet.replay_shards=2")
    code = f.finish(240)
    print(json.dumps(f.summary))
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the sharded fleet reaches 475 (exit {code}: {f.summary.get('reason')}, eval {f.summary.get('eval_mean')})"
    return check_shards(f, 2, 4, queue), f.processes["learner-0"]["counters"]


@pytest.mark.timeout(300)
def test_sharded_dqn(launch):
    shards, learner = learn_sharded(launch, "shard-dqn", "cartpole_dqn.yaml")
    for r, c in enumerate(shards):
        table = c.get("table_replay", {})
        assert table.get("samples", 0) > 0, f"the learner sampled from shard {r}: {c}"
    sizes = learner.get("shard_size", {})
    assert sizes.get("0", 0) > 0 and sizes.get("1", 0) > 0, f"the learner heard both shards' sizes: {learner}"
    assert learner.get("rejected_unrequested_reply", 0) == 0 and learner.get("rejected_not_the_runs_replay", 0) == 0, learner
    # The rate limit holds across the shards: each shard keeps samples within its error buffer
    # (samples_per_insert 32 + 64 x (inflight 4 + 1) = 352) of 32 per insert after its warm-up
    # (learning_starts 1000 / 2 shards), so the run as a whole within two of them.
    inserts = sum(c["table_replay"]["inserts"] for c in shards)
    sampled = sum(c["table_replay"]["samples"] for c in shards)
    assert abs(32 * (inserts - 2 * 500) - sampled) <= 2 * 352, \
        f"{sampled} samples for {inserts} inserts: the run's ratio is 32 within the shards' error buffers"
    # Balanced actors, balanced shards: each sampled in proportion to what it holds (the split
    # itself, for shards of different sizes, is sharded_learner_test's).
    samples = [c["table_replay"]["samples"] for c in shards]
    sizes_now = [c["size"] for c in shards]
    share = samples[0] / sum(samples)
    expected = sizes_now[0] / sum(sizes_now)
    assert abs(share - expected) < 0.1, f"shard 0 gave {share:.3f} of the samples, holds {expected:.3f} of the data"


@pytest.mark.timeout(300)
def test_sharded_ppo(launch):
    shards, learner = learn_sharded(launch, "shard-ppo", "cartpole_ppo.yaml", queue=True)
    assert learner.get("updates", 0) > 0, learner
    # Every update takes one chunk of each actor: both queues gave as many as they took.
    assert abs(shards[0]["requests_served"] - shards[1]["requests_served"]) <= 8, shards


@pytest.mark.timeout(300)
def test_shard_sigkill(launch, wait_for):
    # As tests/fleet/test_replay_recovery.py's test_replay_sigkill, one shard of two.
    f = launch("shard-kill", "cartpole_dqn.yaml", "--actors", "4", "--set", "fleet.replay_shards=2",
               "--set", "fleet.snapshot_seconds=3", "--set", "eval.after=60000", "--set", "eval.every=10000",
               "--set", "eval.episodes=10", "--set", "stop.env_steps=300000")
    f.wait_ready()

    def shard(r):
        return f.status().get(f"replay-{r}", {}).get("counters", {})

    wait_for(lambda: shard(1).get("steps", 0) >= 3000 and shard(1).get("snapshot", {}).get("count", 0) >= 1, 120,
             "shard 1 to accept 3000 steps and write a snapshot")
    count = shard(1)["snapshot"]["count"]
    wait_for(lambda: shard(1).get("snapshot", {}).get("count", 0) > count, 30, "shard 1's next snapshot")
    before = shard(1)
    snaps = [n for n in os.listdir(os.path.join(f.dir, "snapshots")) if n.startswith("replay-shard1-")]
    assert snaps, "shard 1 snapshots under a name of its own"
    pids = [p for p in f.pids((b"replay",)) if b"--index\x001" in open(f"/proc/{p}/cmdline", "rb").read()]
    assert len(pids) == 1, f"one process of shard 1: {pids}"
    os.kill(pids[0], signal.SIGKILL)
    code = f.finish(240)
    print(json.dumps(f.summary))
    assert f.summary.get("restarts", {}).get("replay") == 1, f"one replay restart: {f.summary.get('restarts')}"
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the run reaches 475 after the shard's restart (exit {code}: {f.summary.get('reason')})"
    shards = check_shards(f, 2, 4)
    killed, other = shards[1], shards[0]
    assert killed.get("restored") == 1 and other.get("restored") == 0, "shard 1 restored, shard 0 never restarted"
    assert killed.get("restored_steps", 0) >= before["snapshot"]["steps"] > 0, (killed, before)
    assert killed.get("missing_steps") == 0 and other.get("missing_steps") == 0, "no chunk missing on either shard"
    recovery = f.summary.get("replay_recovery", {})
    assert recovery.get("transitions_lost") == 0, recovery
    assert [d["replay"] for d in recovery.get("deaths", [])] == ["replay-1"], recovery
    for key, p in f.processes.items():
        if key.startswith("actor-"):
            restarts = p["counters"].get("resend", {}).get("replay_restarts")
            expected = 1 if int(key.split("-")[1]) % 2 == 1 else 0
            assert restarts == expected, f"{key} saw {restarts} restarts of its own shard (expected {expected})"


@pytest.mark.parametrize("settings,message", [
    (["fleet.replay_shards=3"], "fleet.replay_shards is 3 but fleet.actors 2"),
    (["fleet.replay_shards=0"], "replay_shards"),
    (["fleet.replay_shards=2", "dqn.batch_size=1"], "dqn.batch_size 1 with fleet.replay_shards 2"),
    (["fleet.replay_shards=2", "dqn.buffer_size=100", "dqn.learning_starts=10"],
     "fit one shard's share of dqn.buffer_size (50)"),
], ids=["more_than_actors", "none", "batch_below_shards", "batch_above_share"])
def test_too_many_shards(ddsrl, configs, tmp_path, domain, settings, message):
    sets = [a for s in settings for a in ("--set", s)]
    out = subprocess.run([ddsrl, "launch", os.path.join(configs, "cartpole_dqn.yaml"), "--actors", "2", *sets,
                          "--run-dir", str(tmp_path / "r"), "--domain", str(domain)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0, "refused"
    assert message in out.stderr, out.stderr
    assert not os.path.exists(tmp_path / "r" / "replay.log"), "nothing started"
