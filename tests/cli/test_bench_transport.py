"""`ddsrl bench transport` (README "What each profile moves"): a real replay process, end to end.

Short runs (1 s per mode, 2 writers), so the figures are not judged here (benchmarks are not
timed tests); what is: every mode ran, nothing was lost or refused on the lossless default
profile, the replay process counted every chunk the writers sent with the transitions a chunk
of the config carries, the learner stand-in was served batches (the rate limiter as configured
lets sampling through), and bad arguments are refused with a message naming them.
"""
import json
import os
import re
import shutil
import subprocess
import time

import pytest


def bench(ddsrl, domain, *args, timeout=240):
    return subprocess.run([ddsrl, "bench", "transport", "--domain", str(domain), *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.timeout(240)
def test_every_mode_through_a_replay_process(ddsrl, domain):
    p = bench(ddsrl, domain, "--writers", "2", "--seconds", "1", "--param-readers", "1", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["env"] == "CartPole-v1" and out["chunk_steps"] == 16 and out["transitions_per_chunk"] == 16
    for mode in ("raw", "layer", "replay", "intake"):
        m = out[mode]
        assert m["samples"] > 0, (mode, m)
        assert m["loss"] == 0, (mode, m)
        assert m["rejected"] == 0, (mode, m)
        assert m["samples_per_second"] > 0 and m["latency_p50_ms"] >= 0, (mode, m)
    for mode in ("layer", "replay", "intake"):
        # Transitions are counted by whoever took the chunks: 16 per chunk.
        assert abs(out[mode]["transitions_per_second"] / out[mode]["samples_per_second"] - 16) < 1e-6, out[mode]
    # The preset's rate limiter (32 samples per insert) admits sampling once 1000 are in.
    assert out["replay"]["sampled_transitions_per_second"] > 0, out["replay"]
    assert out["parameters"]["received"] > 0


@pytest.mark.timeout(120)
def test_chunk_steps_and_config(ddsrl, domain):
    p = bench(ddsrl, domain, "--writers", "1", "--seconds", "0.5", "--param-readers", "1", "--modes", "intake",
              "--chunk-steps", "4", "--config", "pendulum_sac", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["env"] == "Pendulum-v1" and out["transitions_per_chunk"] == 4, out
    assert "raw" not in out and out["intake"]["loss"] == 0 and out["intake"]["rejected"] == 0, out


def test_refuses_what_it_cannot_run(ddsrl, domain, tmp_path):
    p = bench(ddsrl, domain, "--config", "cartpole_ppo", timeout=60)
    assert p.returncode != 0 and "off-policy" in p.stderr, p.stderr
    for bad in (["--chunk-steps", "0"], ["--chunk-steps", "nan"], ["--modes", "raw,bogus"], ["--seconds", "nan"],
                ["--config", "no_such_preset"], ["--writers", "0"]):
        p = bench(ddsrl, domain, *bad, timeout=60)
        assert p.returncode != 0 and bad[0] in p.stderr + p.stdout or bad[1] in p.stderr, (bad, p.stderr)
    broken = tmp_path / "broken.yaml"
    broken.write_text("env: CartPole-v1\nalgorithm: dqn\ndqn: {batch_size: -3}\n")
    p = bench(ddsrl, domain, "--config", str(broken), timeout=60)
    assert p.returncode != 0 and "broken.yaml" in p.stderr, p.stderr


@pytest.mark.timeout(240)
def test_a_failed_writer_leaves_the_log_its_error_names(ddsrl, domain, tmp_path):
    """A writer process that fails (here: its actor identity is a monitor's, which may not
    publish Experience) fails the bench, naming that writer's log, and the log is there."""
    keys = tmp_path / "keys"
    init = subprocess.run([ddsrl, "security", "init", str(keys)], capture_output=True, text=True, timeout=60)
    assert init.returncode == 0, init.stderr
    shutil.rmtree(keys / "actor")
    shutil.copytree(keys / "monitor", keys / "actor")
    p = bench(ddsrl, domain, "--modes", "layer", "--seconds", "1", "--security", str(keys))
    assert p.returncode == 1, (p.returncode, p.stderr)
    named = re.search(r"bench writer \d+ \(layer\) failed; its log: (\S+)", p.stderr)
    assert named, p.stderr
    log = named.group(1)
    try:
        assert os.path.exists(log), f"the log the error names is gone: {log}"
        assert "may not publish" in open(log).read(), open(log).read()[-2000:]
    finally:
        shutil.rmtree(os.path.dirname(log), ignore_errors=True)


def locked_by_tree(root):
    """The /dev/shm lock files ("..._el") that process `root` and its descendants hold (flock)."""
    children = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/stat") as f:
                children.setdefault(int(f.read().rsplit(")", 1)[1].split()[1]), []).append(int(pid))
        except (OSError, IndexError, ValueError):
            pass
    tree, todo = set(), [root]
    while todo:
        pid = todo.pop()
        tree.add(pid)
        todo.extend(children.get(pid, []))
    inodes = set()
    with open("/proc/locks") as locks:
        for line in locks:
            parts = line.replace("->", "").split()
            if len(parts) >= 6 and parts[1] == "FLOCK" and int(parts[4]) in tree:
                inodes.add(int(parts[5].rsplit(":", 1)[1]))
    names = set()
    for name in os.listdir("/dev/shm"):
        try:
            if name.endswith("_el") and os.stat(os.path.join("/dev/shm", name)).st_ino in inodes:
                names.add(name)
        except OSError:
            pass
    return names


@pytest.mark.timeout(120)
def test_a_killed_bench_leaves_nothing_that_clean_does_not_remove(ddsrl, domain):
    """SIGKILLed, the bench cannot remove its scratch folder (/tmp/ddsrl-bench-XXXXXX) or its
    Fast DDS files; its run registry entry names both, and `ddsrl clean` removes them."""
    p = subprocess.Popen([ddsrl, "bench", "transport", "--domain", str(domain), "--modes", "layer", "--seconds", "60"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    entry = f"/dev/shm/ddsrl-runs/bench-transport-{p.pid}.json"
    deadline = time.monotonic() + 60
    scratch = None
    held = set()  # what the bench's processes held locked, up to the kill
    try:
        # Its entry with the scratch folder and, once the writers publish, their segments.
        while time.monotonic() < deadline and p.poll() is None:
            try:
                with open(entry) as f:
                    e = json.load(f)
                if e.get("files") and os.path.isdir(e.get("scratch", "")):
                    scratch = e["scratch"]
                    break
            except (OSError, ValueError):
                pass
            time.sleep(0.05)
        assert scratch, f"the bench recorded its scratch folder and Fast DDS files in {entry}"
        held = locked_by_tree(p.pid)
    finally:
        p.kill()
        p.wait()
    assert re.fullmatch(r"/tmp/ddsrl-bench-\w{6}", scratch), scratch
    assert os.path.isdir(scratch), "killed, it left its folder"
    files = [os.path.join("/dev/shm", n) for n in e["files"]]
    assert any(os.path.exists(f) for f in files), f"killed, it left its Fast DDS files: {files}"
    # Its writers die with it (PR_SET_PDEATHSIG); a segment is removed only when nobody holds
    # it (Fast DDS's lock test), so the first clean may leave one a writer still held.
    c = subprocess.run([ddsrl, "clean"], capture_output=True, text=True, timeout=60)
    assert c.returncode == 0, c.stderr
    removed = re.search(r"removed (\d+) Fast DDS files and (\d+) benchmark folders", c.stdout)
    assert removed, c.stdout
    if f"bench-transport-{p.pid}" in c.stdout:  # this clean took the dead run: it names and counts it
        assert int(removed.group(1)) >= 1 and int(removed.group(2)) >= 1, c.stdout
    else:
        # Another cleaner claimed it first: every launcher starting meanwhile (a concurrent
        # test's) cleans dead runs too, and a run is cleaned by one cleaner only. What it must
        # remove is gone once it finished.
        print(f"the dead bench was cleaned by another cleaner; this clean printed: {c.stdout.strip()}")
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and (os.path.exists(scratch) or any(
                n.startswith(f"bench-transport-{p.pid}.json") for n in os.listdir("/dev/shm/ddsrl-runs"))):
            time.sleep(0.05)
    assert not os.path.exists(scratch), f"ddsrl clean removed the dead bench's folder: {c.stdout}"
    assert not os.path.exists(entry), "and its entry"
    # Every segment its processes held is gone, those it had not recorded yet too (a writer
    # started in the last second before the kill; launcher/shm_cleanup.hpp).
    participants = {n for n in held if not n.startswith("fastrtps_port")}
    assert participants, f"the bench's processes held segments: {held}"
    left = sorted(n for n in participants if os.path.exists(f"/dev/shm/{n}"))
    assert not left, f"ddsrl clean removed every segment of the killed bench: {left} left"
