#!/usr/bin/env python3
"""Multiprocess integration tests of the DDS fleet, through the real `ddsrl` binary.

Usage: fleet_test.py DDSRL SOURCE_DIR DOMAIN CASE

Each case runs in its own DDS domain (DOMAIN, distinct per ctest entry) and partition (a run
name with this process's id), bounds its own time, waits on conditions (a line in a log, a
row in metrics.csv), never on a fixed sleep, and on the way out, pass or fail, kills whatever
of its run is left and checks that nothing of it remains: no process, no abandoned Fast DDS
file in /dev/shm.

Cases:
  learn-ppo      CartPole-v1 PPO fleet of 3 actors reaches 475 through DDS
  learn-dqn      CartPole-v1 DQN fleet of 3 actors reaches 475 through DDS
  isolation      two fleets at once on the same domain never see each other's data
  late-actor     an actor started late gets the current parameters at once and contributes
  sigkill        an actor killed with SIGKILL is restarted and the run still meets its rule
  sigint         SIGINT to the launcher ends every child within 5 s, no orphans
  multihost      the fleet discovers itself through a discovery server (multihost.xml)
  checkpoint     `ddsrl control checkpoint` reaches every process; learner and replay write theirs
  wrong-layout   an actor whose config builds another network refuses the run's parameters
"""
import fcntl
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

DDSRL, SOURCE, DOMAIN, CASE = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
CONFIGS = os.path.join(SOURCE, "deploy", "configs")
TAG = f"t{os.getpid()}"
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def wait_for(condition, seconds, what):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise TimeoutError(f"timed out after {seconds} s waiting for {what}")


def run_processes(run, roles=(b"replay", b"learner", b"actor")):
    """Pids of this run's live role processes (their command line names the run)."""
    pids = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                args = f.read().split(b"\0")
            with open(f"/proc/{pid}/stat") as f:
                state = f.read().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z" and run.encode() in args and b"--run" in args and args[1:2] and args[1] in roles:
            pids.append(int(pid))
    return pids


class ShmWatcher(threading.Thread):
    """Records which /dev/shm files the test's runs hold locked (/proc/locks) while they run,
    so that afterwards the test can tell their leftovers from other tests' files."""

    def __init__(self):
        super().__init__(daemon=True)
        self.pids, self.names, self.done = set(), set(), threading.Event()

    def run(self):
        while not self.done.wait(0.1):
            pids = set(self.pids)
            for f in launches:
                pids.update(run_processes(f.run, (b"replay", b"learner", b"actor", b"launch")))
            inodes = set()
            try:
                with open("/proc/locks") as locks:
                    for line in locks:
                        parts = line.replace("->", "").split()
                        if len(parts) >= 6 and parts[1] == "FLOCK" and int(parts[4]) in pids:
                            inodes.add(int(parts[5].rsplit(":", 1)[1]))
            except OSError:
                continue
            if inodes:
                for name in os.listdir("/dev/shm"):
                    try:
                        if os.stat(os.path.join("/dev/shm", name)).st_ino in inodes:
                            self.names.add(name)
                    except OSError:
                        pass


def lock_is_free(path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False
    finally:
        os.close(fd)


def leftovers(watcher):
    """Fast DDS files of this test's runs that outlived them: segments they held whose owner is
    gone, and port files of this test's domain that no listener holds."""
    left = [n for n in watcher.names if n.endswith("_el") and lock_is_free(os.path.join("/dev/shm", n))]
    first = 7400 + 250 * DOMAIN
    for name in os.listdir("/dev/shm"):
        if name.startswith("fastrtps_port") and name[13:].isdigit() and first <= int(name[13:]) < first + 250:
            lock = os.path.join("/dev/shm", name + "_el")
            if not os.path.exists(lock) or lock_is_free(lock):
                left.append(name)
    return left


class Launch:
    """`ddsrl launch` in the background, its stderr kept in a file we can wait on."""

    def __init__(self, tmp, name, config, *extra, domain=DOMAIN):
        self.run = f"{name}-{TAG}"
        self.dir = os.path.join(tmp, self.run)
        self.err_path = os.path.join(tmp, self.run + ".stderr")
        self.err = open(self.err_path, "w")
        self.proc = subprocess.Popen(
            [DDSRL, "launch", os.path.join(CONFIGS, config), "--run", self.run, "--domain", str(domain),
             "--run-dir", self.dir, "--json", *extra],
            stdout=subprocess.PIPE, stderr=self.err, text=True)

    def stderr(self):
        with open(self.err_path) as f:
            return f.read()

    def wait_ready(self, seconds=60):
        wait_for(lambda: "processes ready" in self.stderr() or self.proc.poll() is not None, seconds,
                 f"{self.run} to be ready")
        if "processes ready" not in self.stderr():
            raise RuntimeError(f"{self.run} ended before it was ready:\n{self.stderr()}")

    def metrics(self):
        try:
            with open(os.path.join(self.dir, "metrics.csv")) as f:
                rows = f.read().strip().splitlines()
        except OSError:
            return []
        head = rows[0].split(",") if rows else []
        return [dict(zip(head, r.split(","))) for r in rows[1:]]

    def status(self):
        try:
            with open(os.path.join(self.dir, "status.json")) as f:
                return json.load(f)["processes"]
        except (OSError, ValueError, KeyError):
            return {}

    def guests(self):
        try:
            with open(os.path.join(self.dir, "status.json")) as f:
                return json.load(f).get("guests", {})
        except (OSError, ValueError):
            return {}

    def finish(self, seconds):
        out, _ = self.proc.communicate(timeout=seconds)
        lines = out.strip().splitlines()
        self.summary = json.loads(lines[-1]) if lines else {}
        with open(os.path.join(self.dir, "summary.json")) as f:
            self.processes = json.load(f)["processes"]
        return self.proc.returncode

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        for pid in run_processes(self.run, (b"replay", b"learner", b"actor", b"launch")):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass


def learn(tmp, config):
    f = Launch(tmp, "learn", config, "--actors", "3")
    launches.append(f)
    code = f.finish(240)
    print(json.dumps(f.summary))
    check(code == 0, f"launch exits 0 (got {code}: {f.summary.get('reason')})")
    check(f.summary.get("target_reached") is True, f"evaluation {f.summary.get('eval_mean')} reaches 475")
    check(f.summary.get("actors") == 3, "three actors")
    replay = f.processes["replay-0"]["counters"]
    check(replay.get("rejected", 1) == 0, "the replay rejected nothing")
    check(set(replay.get("chunks_from", {})) == {"0", "1", "2"}, "every actor's chunks reached the replay")
    check(os.path.getsize(os.path.join(f.dir, "policy.bin")) > 0, "the final policy is in the run folder")
    evaluation = subprocess.run([DDSRL, "eval", os.path.join(f.dir, "policy.bin"), "--json"], capture_output=True,
                                text=True, timeout=120)
    again = json.loads(evaluation.stdout.strip().splitlines()[-1])
    check(again["eval_mean"] >= 400, f"ddsrl eval of the saved policy: {again['eval_mean']}")
    for log in ["replay.log", "learner.log", "actor-0.log", "actor-2.log", "metrics.csv", "config.yaml"]:
        check(os.path.exists(os.path.join(f.dir, log)), f"run folder has {log}")


def isolation(tmp):
    # Same domain on purpose: only the partition keeps them apart.
    a = Launch(tmp, "iso-a", "cartpole_dqn.yaml", "--actors", "2", "--set", "seed=1")
    b = Launch(tmp, "iso-b", "cartpole_ppo.yaml", "--actors", "2", "--set", "seed=2")
    launches.extend([a, b])
    codes = [a.finish(240), b.finish(240)]
    for f, code in zip([a, b], codes):
        replay = f.processes["replay-0"]["counters"]
        check(code == 0, f"{f.run} exits 0 (got {code}: {f.summary.get('reason')})")
        # The other fleet's chunks would carry its run name (rejected as wrong_run) or sizes.
        check(replay.get("rejected", 1) == 0, f"{f.run}'s replay saw no foreign chunk: {replay}")
        check(set(replay.get("chunks_from", {})) <= {"0", "1"}, f"{f.run}'s replay heard only its two actors")


def late_actor(tmp):
    # DQN with no target (eval.every 0) and a large budget: runs until we stop it.
    f = Launch(tmp, "late", "cartpole_dqn.yaml", "--actors", "2", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    launches.append(f)
    f.wait_ready()
    wait_for(lambda: any(int(r["policy_version"]) >= 5 for r in f.metrics()), 60, "parameters version 5")
    log_path = os.path.join(tmp, "late-actor.log")
    with open(log_path, "w") as log:
        late = subprocess.Popen([DDSRL, "actor", os.path.join(f.dir, "config.yaml"), "--run", f.run, "--domain",
                                 str(DOMAIN), "--index", "7"], stdout=log, stderr=log)
    started = time.monotonic()
    try:
        def late_version():
            with open(log_path) as l:
                for line in l:
                    if "parameters version" in line:
                        return line
        line = wait_for(late_version, 30, "the late actor's first parameters")
        got = time.monotonic() - started
        version = int(line.split("parameters version")[1].split()[0])
        check(version >= 5, f"the late actor's first parameters are current (version {version}), not the initial ones")
        check(got < 10, f"received {got:.2f} s after start, at once (transient-local)")
        # Its experience reaches the replay: the replay's counters, as the launcher's
        # status.json shows them each second.
        wait_for(lambda: f.status().get("replay-0", {}).get("counters", {}).get("chunks_from", {}).get("7", 0) >= 3,
                 30, "three chunks of the late actor in the replay")
        wait_for(lambda: "actor-7" in f.guests(), 30, "the launcher to hear the late actor")
    finally:
        f.proc.send_signal(signal.SIGINT)
        code = f.finish(30)
        late.wait(timeout=30)  # the launcher's stop command reaches it too: same run
    with open(log_path) as l:
        text = l.read()
    print(text.strip())
    check(late.returncode == 0, f"the late actor obeyed the run's stop command (exit {late.returncode})")
    chunks = f.processes["replay-0"]["counters"].get("chunks_from", {}).get("7", 0)
    check(chunks > 0, f"the replay accepted {chunks} chunks from the late actor")
    check(code == 130, f"launch reports the interruption (exit {code})")


def sigkill(tmp):
    # Budget-only stop (no early target) so the run is still going when we kill an actor.
    f = Launch(tmp, "kill", "cartpole_ppo.yaml", "--actors", "3", "--set", "eval.every=0",
               "--set", "stop.env_steps=150000")
    launches.append(f)
    f.wait_ready()
    victims = run_processes(f.run, (b"actor",))
    check(len(victims) == 3, f"three actor processes ({len(victims)})")
    os.kill(victims[0], signal.SIGKILL)
    code = f.finish(240)
    print(json.dumps(f.summary))
    check(f.summary.get("actor_restarts", 0) >= 1, f"the launcher restarted the actor ({f.summary.get('actor_restarts')})")
    check("restarting" in f.stderr(), "and said so")
    check(code == 0, f"the run still meets its rule (exit {code}: {f.summary.get('reason')})")


def sigint(tmp):
    f = Launch(tmp, "int", "cartpole_ppo.yaml", "--actors", "3", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    launches.append(f)
    f.wait_ready()
    children = run_processes(f.run)
    check(len(children) == 5, f"replay, learner and three actors are running ({len(children)})")
    t0 = time.monotonic()
    f.proc.send_signal(signal.SIGINT)
    code = f.finish(30)
    took = time.monotonic() - t0
    wait_for(lambda: not run_processes(f.run), 5, "no process of the run left")
    check(took < 5.0, f"launcher and every child ended {took:.2f} s after SIGINT")
    check(code == 130, f"exit status 130 for an interruption (got {code})")
    check(f.summary.get("reason") == "interrupted", "the summary says interrupted")


def multihost(tmp):
    # multihost.xml as a user would edit it: the discovery server's address (here loopback,
    # on a port of this test's own).
    port = 11900 + DOMAIN % 100
    with open(os.path.join(SOURCE, "deploy", "qos", "multihost.xml")) as f:
        text = f.read()
    check("<port>11811</port>" in text, "multihost.xml names the discovery server's port")
    qos = os.path.join(tmp, "multihost.xml")
    with open(qos, "w") as f:
        f.write(text.replace("<port>11811</port>", f"<port>{port}</port>"))
    log_path = os.path.join(tmp, "discovery-server.log")
    with open(log_path, "w") as log:
        server = subprocess.Popen(["fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p", str(port)],
                                  stdout=log, stderr=log)
    try:
        wait_for(lambda: "Server is running" in open(log_path).read() or server.poll() is not None, 30,
                 "the discovery server")
        check(server.poll() is None, "the discovery server runs")
        f = Launch(tmp, "multihost", "cartpole_ppo.yaml", "--actors", "2", "--qos", qos)
        launches.append(f)
        code = f.finish(240)
        check(code == 0, f"a fleet on multihost.xml meets its rule (exit {code}: {f.summary.get('reason')})")
        check(f.summary.get("target_reached") is True, "and reaches the target")
    finally:
        server.send_signal(signal.SIGINT)  # SIGKILL would leave its shared-memory files behind
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


def checkpoint(tmp):
    f = Launch(tmp, "ckpt", "cartpole_dqn.yaml", "--actors", "2", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    launches.append(f)
    f.wait_ready()
    wait_for(lambda: any(int(r["policy_version"]) >= 3 for r in f.metrics()), 60, "parameters version 3")
    path = os.path.join(tmp, "ck")
    r = subprocess.run([DDSRL, "control", "checkpoint", "--path", path, "--run", f.run, "--domain", str(DOMAIN),
                        "--expect", "4"], capture_output=True, text=True, timeout=60)
    check(r.returncode == 0, f"ddsrl control delivered the command to replay, learner and 2 actors: {r.stdout}{r.stderr}")
    wait_for(lambda: os.path.exists(path) and os.path.exists(path + ".replay.table"), 30, "both checkpoint files")
    # The learner's checkpoint is a policy file; the replay's a table checkpoint with items.
    wait_for(lambda: os.path.getsize(path + ".replay.table") > 1000, 30, "the replay's table on disk")
    ev = subprocess.run([DDSRL, "eval", path, "--episodes", "3", "--json"], capture_output=True, text=True, timeout=60)
    check(ev.returncode == 0, f"the learner's checkpoint evaluates: {ev.stderr[-200:]}")
    f.proc.send_signal(signal.SIGINT)
    check(f.finish(30) == 130, "the fleet kept running until interrupted")
    check(f.processes["learner-0"]["restarts"] == 0 and f.processes["replay-0"]["restarts"] == 0,
          "checkpointing stopped nothing")


def wrong_layout(tmp):
    f = Launch(tmp, "layout", "cartpole_dqn.yaml", "--actors", "1", "--set", "eval.every=0",
               "--set", "stop.env_steps=100000000")
    launches.append(f)
    f.wait_ready()
    log_path = os.path.join(tmp, "odd-actor.log")
    with open(log_path, "w") as log:
        odd = subprocess.Popen([DDSRL, "actor", os.path.join(f.dir, "config.yaml"), "--set", "policy.hidden=[32]",
                                "--run", f.run, "--domain", str(DOMAIN), "--index", "9"], stdout=log, stderr=log)
    try:
        line = wait_for(lambda: next((l for l in open(log_path) if "refused parameters" in l), None), 30,
                        "the refusal in the odd actor's log")
        print(line.strip())
        check("does not match" in line and "q 4-32-2" in line, "the refusal names both layouts")
        check(odd.poll() is None, "the odd actor keeps running (and waiting)")
        # The launcher has discovered it (its heartbeats arrive) before the run is stopped.
        wait_for(lambda: "actor-9" in f.guests(), 30, "the launcher to hear the odd actor")
        check(f.guests()["actor-9"]["state"] == "starting", "it reports that it is still waiting for weights")
    finally:
        f.proc.send_signal(signal.SIGINT)
        f.finish(30)
        odd.wait(timeout=30)
    check("9" not in f.processes["replay-0"]["counters"].get("chunks_from", {}),
          "it published no experience with weights it does not have")


launches = []
watcher = ShmWatcher()
watcher.start()
with tempfile.TemporaryDirectory() as tmp:
    try:
        {"learn-ppo": lambda: learn(tmp, "cartpole_ppo.yaml"),
         "learn-dqn": lambda: learn(tmp, "cartpole_dqn.yaml"),
         "isolation": lambda: isolation(tmp),
         "late-actor": lambda: late_actor(tmp),
         "sigkill": lambda: sigkill(tmp),
         "sigint": lambda: sigint(tmp),
         "multihost": lambda: multihost(tmp),
         "checkpoint": lambda: checkpoint(tmp),
         "wrong-layout": lambda: wrong_layout(tmp)}[CASE]()
    except Exception as e:  # a timeout or a crash is a failure, and still cleans up
        check(False, f"{type(e).__name__}: {e}")
        for f in launches:
            print(f"--- {f.run} stderr ---\n{f.stderr()}")
    finally:
        for f in launches:
            left = run_processes(f.run)
            f.kill()
            check(not left, f"no process of {f.run} outlived the test ({left})")
        watcher.done.set()
        watcher.join()
        left = leftovers(watcher)
        check(not left, f"no abandoned Fast DDS file of the test's runs in /dev/shm ({left}; "
                        f"{len(watcher.names)} files seen in use)")
print(f"{0 if failures else 1} passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
