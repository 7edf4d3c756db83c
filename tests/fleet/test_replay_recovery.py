"""The replay survives: a CartPole DQN fleet (`ddsrl launch`, 3 actors, replay snapshots every
few seconds) whose replay is SIGKILLed mid-run, and whose newest replay snapshot is corrupt.

  test_replay_sigkill  the restarted replay restores its newest snapshot (table, steps), the
                       actors resend what it lacks: zero transitions lost (the summary's
                       replay_recovery and the replay's own missing_steps), the run reaches 475
  test_replay_corrupt_snapshot[truncate|flip]  the newest replay snapshot is truncated or has a
                       byte flipped while the replay is down: the previous one is restored, the
                       reason logged (file and section), still nothing lost, 475 reached
  test_replay_killed_twice[mid_resend|after_resend]  the restarted replay is SIGKILLed again
                       before it wrote a snapshot of its own (while the actors are still
                       resending to it, or once it holds more than its predecessor had): the
                       third life restores the same snapshot, the actors resend everything both
                       dead lives had taken in, nothing lost, 475 reached

Each test has its own domain and partition (tests/fleet/conftest.py) and waits on conditions
with deadlines. By hand:
  /usr/bin/python3 -m pytest tests/fleet/test_replay_recovery.py --ddsrl build/ddsrl
"""
import glob
import json
import os
import signal
import subprocess

import pytest

from conftest import read


def replay_counters(f):
    return f.status().get("replay-0", {}).get("counters", {})


def snapshot_count(f):
    return replay_counters(f).get("snapshot", {}).get("count", 0)


def wait_for_fresh_snapshot(f, wait_for, at_least_steps, at_least_count):
    """Waits until the replay accepted `at_least_steps` and wrote `at_least_count` snapshots, then
    for the next snapshot to show in status.json: a kill right after it comes seconds before the
    one after (fleet.snapshot_seconds), so the newest snapshot is the one status.json describes."""
    wait_for(lambda: replay_counters(f).get("steps", 0) >= at_least_steps and snapshot_count(f) >= at_least_count,
             120, f"the replay to accept {at_least_steps} steps and write {at_least_count} snapshots")
    count = snapshot_count(f)
    wait_for(lambda: snapshot_count(f) > count, 30, "the next replay snapshot")
    return replay_counters(f)


def kill_replay(f, wait_for):
    pids = f.pids((b"replay",))
    assert len(pids) == 1, f"one replay process ({pids})"
    os.kill(pids[0], signal.SIGKILL)
    wait_for(lambda: pids[0] not in f.pids((b"replay",)), 10, "the replay to die")
    return pids[0]


def replay_life(f, incarnation):
    """The replay's status.json entry once its incarnation `incarnation` is ready, else None."""
    p = f.status().get("replay-0", {})
    return p if p.get("incarnation") == incarnation and p.get("ready") else None


def check_recovered(f, code, before):
    """What both tests promise once the run is over."""
    print(json.dumps(f.summary))
    recovery = f.summary.get("replay_recovery", {})
    print("replay_recovery", json.dumps(recovery))
    assert f.summary.get("restarts", {}).get("replay") == 1, f"the replay was restarted once: {f.summary.get('restarts')}"
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the run reaches 475 after the replay restart (exit {code}: {f.summary.get('reason')})"
    replay = f.processes["replay-0"]["counters"]
    assert replay.get("restored") == 1, f"the restarted replay restored a snapshot: {replay}"
    # Zero transitions lost: every chunk number of every actor taken in (exact), and the
    # launcher's account (accepted before the death - restored + re-delivered) at zero.
    assert replay.get("missing_steps") == 0 and replay.get("missing_chunks") == 0, f"no chunk missing: {replay}"
    assert f.summary.get("transitions_lost") == 0 and recovery.get("transitions_lost") == 0, recovery
    death = recovery["deaths"][0]
    assert death["accepted_before"] >= before["steps"], death
    assert death["restored"] + death["redelivered"] >= death["accepted_before"], death
    for key, p in f.processes.items():
        if key.startswith("actor-"):
            resend = p["counters"].get("resend", {})
            assert resend.get("replay_restarts") == 1, f"{key} saw the restarted replay: {resend}"
            assert resend.get("overflow") == 0, f"{key} never dropped a chunk it might have to resend: {resend}"
    return replay


@pytest.mark.timeout(300)
def test_replay_sigkill(launch, wait_for):
    # No evaluation before 60k env steps, well after the restarted replay is back (with the
    # first at 20k a run once ended on its target while the replay was dead: the fleet makes
    # 2.8k steps/s here), then one of 10 episodes every 10k up to 300k: DQN on CartPole peaks
    # and falls back between evaluations (with one per 60k, 5 in all, a CI run missed 475 at
    # every one, 380.7 the last; with one per 20k another peaked at 461 between 119s).
    f = launch("replay-kill", "cartpole_dqn.yaml", "--actors", "3", "--set", "fleet.snapshot_seconds=4",
               "--set", "eval.after=60000", "--set", "eval.every=10000", "--set", "eval.episodes=10",
               "--set", "stop.env_steps=300000")
    f.wait_ready()
    before = wait_for_fresh_snapshot(f, wait_for, 4000, 1)
    kill_replay(f, wait_for)
    code = f.finish(240)
    replay = check_recovered(f, code, before)
    # The table came back with the newest snapshot's contents.
    snap = before["snapshot"]
    assert replay["restored_steps"] == snap["steps"], f"restored {replay['restored_steps']} steps, snapshot {snap}"
    assert replay["restored_items"] == snap["items"], f"restored {replay['restored_items']} items, snapshot {snap}"
    log = read(os.path.join(f.dir, "replay.log"))
    line = next((l for l in log.splitlines() if "] restored " in l), "")
    assert f"table replay {snap['items']} items" in line, f"the replay says what it restored: {line!r}"
    assert replay["steps"] > snap["steps"], "and went on accepting experience"


@pytest.mark.timeout(300)
@pytest.mark.parametrize("damage", ["truncate", "flip"])
def test_replay_corrupt_snapshot(launch, wait_for, damage):
    # Evaluations as in test_replay_sigkill: none before the restarted replay is back.
    f = launch(f"replay-{damage}", "cartpole_dqn.yaml", "--actors", "3", "--set", "fleet.snapshot_seconds=3",
               "--set", "eval.after=60000", "--set", "eval.every=10000", "--set", "eval.episodes=10",
               "--set", "stop.env_steps=300000")
    f.wait_ready()
    before = wait_for_fresh_snapshot(f, wait_for, 3000, 2)
    # The launcher is held while the replay is dead, so that its restart finds the damage.
    os.kill(f.proc.pid, signal.SIGSTOP)
    try:
        kill_replay(f, wait_for)
        snaps = sorted(glob.glob(os.path.join(f.dir, "snapshots", "replay-*.snap")))
        assert len(snaps) == 2, f"the newest two replay snapshots are kept: {snaps}"
        newest, previous = snaps[-1], snaps[-2]
        size = os.path.getsize(newest)
        with open(newest, "r+b") as s:
            if damage == "truncate":
                s.truncate(size // 2)
            else:
                s.seek(size // 2)
                byte = s.read(1)
                s.seek(size // 2)
                s.write(bytes([byte[0] ^ 0x40]))
    finally:
        os.kill(f.proc.pid, signal.SIGCONT)
    code = f.finish(240)
    log = read(os.path.join(f.dir, "replay.log"))
    skipped = next((l for l in log.splitlines() if "not used" in l), "")
    print(skipped)
    assert os.path.basename(newest) in skipped and "falling back" in skipped, \
        f"the replay says which snapshot it skipped and why: {skipped!r}"
    assert ("truncated" in skipped or "checksum" in skipped or "trailer" in skipped), f"a reason: {skipped!r}"
    restored = next((l for l in log.splitlines() if "] restored " in l), "")
    assert os.path.basename(previous) in restored, f"the previous snapshot was restored: {restored!r}"
    replay = check_recovered(f, code, before)
    assert replay["restore_skipped"] == 1, replay
    assert replay["restored_steps"] < before["snapshot"]["steps"], "the previous snapshot holds less than the newest"


@pytest.mark.timeout(600)
@pytest.mark.parametrize("when", ["mid_resend", "after_resend"])
def test_replay_killed_twice(launch, ddsrl, domain, wait_for, when):
    """Issue #9 (seen in fleet_chaos): the restarted replay SIGKILLed again before it wrote a
    snapshot of its own. Snapshots every 30 s, so that only an explicit checkpoint writes one
    before the kills (each life is killed within seconds); the first kill 8k steps after it, so
    that there is much to resend. (Not much longer: after a restart the actors keep their
    chunks back to the restored snapshot until the new replay has written two, 60 s here, and
    their buffer holds 4096 chunks, about 120 s of an actor of this fleet.) mid_resend failed before the launcher carried a shortfall
    into the next death: 12,336 steps "lost" while missing_steps was 0 and the third life
    had all of them re-delivered."""
    # No evaluation before 90k env steps, after both kills (with evaluations every 60k one CI
    # run ended on its target before the second kill), then one of 10 episodes every 10k: DQN trained long
    # can peak and collapse (357 at 150k, then 30 to 50 up to 600k, with one per 150k).
    f = launch(f"replay-twice-{when}", "cartpole_dqn.yaml", "--actors", "3", "--set", "fleet.snapshot_seconds=30",
               "--set", "eval.after=90000", "--set", "eval.every=10000", "--set", "eval.episodes=10",
               "--set", "stop.env_steps=300000")
    f.wait_ready()
    wait_for(lambda: replay_counters(f).get("steps", 0) >= 3000, 60, "the replay to accept 3000 steps")
    r = subprocess.run([ddsrl, "control", "checkpoint", "--path", "ck", "--run", f.run, "--domain", str(domain)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    wait_for(lambda: snapshot_count(f) >= 1, 30, "the replay's checkpoint snapshot")
    snap = replay_counters(f)["snapshot"]
    # Life 0 takes in 8k steps beyond its only snapshot: what the actors must keep and resend.
    life0 = wait_for(lambda: (lambda c: c if c.get("steps", 0) >= snap["steps"] + 8000 else None)(replay_counters(f)),
                     60, "the replay to accept 8k steps beyond its snapshot")
    assert life0["snapshot"]["count"] == 1, f"one snapshot before the first kill: {life0['snapshot']}"
    kill_replay(f, wait_for)

    # Life 1: restored the same snapshot; killed while the actors are still resending to it, or
    # once it holds more than life 0 had; either way before it writes a snapshot of its own.
    owed = None
    def life1_due():
        p = replay_life(f, 1)
        if not p:
            return None
        c = p.get("counters", {})
        nonlocal owed
        owed = life0["steps"] - c.get("restored_steps", 0)
        if when == "mid_resend":
            # Anything short of all: since the replay takes in a batch of chunks per step, a
            # resend of 8k steps takes about 1.5 s (paced by the learner's sampling), three
            # heartbeats, and the first half of it could fall between two.
            return c if 0 < c.get("redelivered_steps", 0) < 0.9 * owed else None
        return c if c.get("steps", 0) > life0["steps"] else None
    life1 = wait_for(life1_due, 90, f"the restarted replay, {when}")
    print("life 1 killed at", json.dumps({k: life1.get(k) for k in ("steps", "restored_steps", "redelivered_steps")}))
    assert life1["restored_steps"] == snap["steps"], f"life 1 restored the checkpoint's snapshot: {life1}"
    assert life1.get("snapshot", {}).get("count", 0) == 0, f"life 1 wrote no snapshot: {life1.get('snapshot')}"
    kill_replay(f, wait_for)

    code = f.finish(300)
    print(json.dumps(f.summary))
    recovery = f.summary.get("replay_recovery", {})
    print("replay_recovery", json.dumps(recovery))
    assert f.summary.get("restarts", {}).get("replay") == 2, f"the replay was restarted twice: {f.summary.get('restarts')}"
    replay = f.processes["replay-0"]["counters"]
    assert replay.get("restored_steps") == snap["steps"], f"life 2 restored the same snapshot: {replay}"
    assert replay.get("missing_steps") == 0 and replay.get("missing_chunks") == 0, f"no chunk missing: {replay}"
    assert f.summary.get("transitions_lost") == 0 and recovery.get("transitions_lost") == 0, recovery
    # Every actor saw the restarts; one whose turn to resend had not come when life 1 was
    # killed mid-resend may never have heard of life 1 at all (its first ReplayProgress still on
    # the way: seen once here), and resends everything to life 2 alone, which the checks above
    # hold. Some actor resent to life 1 (its redelivered_steps), so some actor saw both.
    seen = {}
    for key, p in f.processes.items():
        if key.startswith("actor-"):
            resend = p["counters"].get("resend", {})
            seen[key] = resend.get("replay_restarts")
            assert seen[key] in (1, 2), f"{key} saw the restarted replays: {resend}"
            assert resend.get("overflow") == 0, f"{key} never dropped a chunk it might have to resend: {resend}"
    assert 2 in seen.values(), f"an actor saw both restarted replays: {seen}"
    if when == "after_resend":
        assert set(seen.values()) == {2}, f"every actor resent to life 1 and saw life 2: {seen}"
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the run reaches 475 after both replay restarts (exit {code}: {f.summary.get('reason')})"


@pytest.mark.timeout(300)
def test_replay_silent_reconnect(launch, wait_for):
    """A replay that stops answering (SIGSTOPped, with a stall bound long enough that the
    launcher leaves it alone) for longer than the learner's reconnect bound: the learner makes
    its request writer and reply reader anew (what a lasting one-way loss needs, README), asks
    again once they match, and the run goes on to 475 when the replay answers again."""
    f = launch("replay-silent", "cartpole_dqn.yaml", "--actors", "2", "--set", "fleet.stall_seconds=600",
               "--set", "stop.env_steps=300000")
    f.wait_ready()
    learner = lambda: f.status().get("learner-0", {}).get("counters", {})
    wait_for(lambda: learner().get("updates", 0) >= 200, 120, "200 updates")
    assert learner().get("replay_reconnects", -1) == 0, learner()
    replay = f.pids((b"replay",))
    assert len(replay) == 1, replay
    os.kill(replay[0], signal.SIGSTOP)
    try:
        wait_for(lambda: "making the request writer(s) and the reply reader anew" in read(os.path.join(f.dir, "learner.log")),
                 90, "the learner to reconnect after 45 s without a reply")
    finally:
        os.kill(replay[0], signal.SIGCONT)
    updates = learner().get("updates", 0)
    wait_for(lambda: learner().get("updates", 0) > updates + 200, 90, "updates again after the reconnect")
    assert learner().get("replay_reconnects", 0) >= 1, learner()
    code = f.finish(200)
    assert code == 0 and f.summary.get("target_reached") is True, (code, f.summary.get("reason"))
    assert f.summary["restarts"]["replay"] == 0, f"the launcher left the silent replay alone: {f.summary['restarts']}"
