"""Fixtures of the multiprocess fleet tests (test_fleet.py): fleets started through the real
`ddsrl launch`, each test in its own DDS domain (the `domain` fixture of tests/conftest.py) and
partition (a run name with this process's id), waiting on conditions (a line in a log, a row
in metrics.csv), never on a fixed sleep.

`launch(name, config, *args)` starts a fleet and returns its Launch. On the way out, pass or
fail, the `fleet` fixture behind it kills whatever of the test's runs is left and checks that
nothing of them remains: no process, no abandoned Fast DDS file in /dev/shm (an error at
teardown says what remained; the files are removed). When the test failed, it shows every
launcher's stderr; the run folders (logs, metrics.csv, status.json) stay in the test's tmp_path.
"""
import fcntl
import json
import os
import re
import signal
import subprocess
import threading
import time

import pytest


TAG = f"t{os.getpid()}"
ROLES = (b"replay", b"learner", b"actor")


def wait_for(condition, seconds, what):
    """condition()'s first true value, polled until a deadline; TimeoutError naming `what` after it."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise TimeoutError(f"timed out after {seconds} s waiting for {what}")


def read(path):
    """The text of a file, "" while it does not exist."""
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return ""


def learner_snapshots(run_dir):
    """Sequence numbers of the learner's snapshots on disk, oldest first."""
    try:
        names = os.listdir(os.path.join(run_dir, "snapshots"))
    except OSError:
        return []
    return sorted(int(m.group(1)) for m in (re.fullmatch(r"learner-(\d+)\.snap", n) for n in names) if m)


def policy_versions(fleet):
    """The policy versions of a fleet's metrics rows, in order."""
    return [int(float(r["policy_version"])) for r in fleet.metrics() if r.get("policy_version")]


def run_processes(run, roles=ROLES):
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

    def __init__(self, launches):
        super().__init__(daemon=True)
        self.launches = launches
        self.pids, self.names, self.done = set(), set(), threading.Event()

    def run(self):
        while not self.done.wait(0.1):
            pids = set(self.pids)
            for f in list(self.launches):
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


def leftovers(watcher, domain):
    """Fast DDS files of this test's runs that outlived them: segments they held whose owner is
    gone, and port files of this test's domain that no listener holds."""
    left = [n for n in watcher.names if n.endswith("_el") and lock_is_free(os.path.join("/dev/shm", n))]
    first = 7400 + 250 * domain
    for name in os.listdir("/dev/shm"):
        if name.startswith("fastrtps_port") and name[13:].isdigit() and first <= int(name[13:]) < first + 250:
            lock = os.path.join("/dev/shm", name + "_el")
            if not os.path.exists(lock) or lock_is_free(lock):
                left.append(name)
    return left


def remove(names):
    """Removes abandoned Fast DDS files once reported (each with its lock file, or the file of
    its lock, and a port's semaphore), so that a failed test leaves no megabytes of segments in
    /dev/shm."""
    for name in names:
        base = name[:-3] if name.endswith("_el") else name
        for path in (base, base + "_el", f"sem.{base}_mutex"):
            try:
                os.unlink(os.path.join("/dev/shm", path))
            except OSError:
                pass


class Launch:
    """`ddsrl launch` in the background, its stderr kept in a file we can wait on."""

    def __init__(self, ddsrl, configs, tmp, name, config, *extra, domain, wrap=()):
        self.ddsrl, self.domain = ddsrl, domain
        self.run = f"{name}-{TAG}"
        self.dir = os.path.join(tmp, self.run)
        self.err_path = os.path.join(tmp, self.run + ".stderr")
        self.err = open(self.err_path, "w")
        self.summary, self.processes = {}, {}
        self.proc = subprocess.Popen(
            [*wrap, ddsrl, "launch", os.path.join(configs, config), "--run", self.run, "--domain", str(domain),
             "--run-dir", self.dir, "--json", *extra],
            stdout=subprocess.PIPE, stderr=self.err, text=True)

    def stderr(self):
        with open(self.err_path) as f:
            return f.read()

    def pids(self, roles=ROLES):
        """Pids of the run's live processes of these roles (by default the launcher's children)."""
        return run_processes(self.run, roles)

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

    def evaluation(self):
        """status.json's "evaluation": whether the launcher is evaluating, and the last result."""
        try:
            with open(os.path.join(self.dir, "status.json")) as f:
                return json.load(f).get("evaluation", {})
        except (OSError, ValueError):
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
        if self.proc.stdout:
            self.proc.stdout.close()
        self.err.close()


@pytest.fixture(name="wait_for")
def wait_for_fixture():
    """wait_for(condition, seconds, what): condition()'s first true value before a deadline."""
    return wait_for


@pytest.fixture
def fleet(has_failed, domain):
    """The test's launches and the watcher of their shared-memory files; at teardown, pass or
    fail, kills what is left of them and fails if any process or Fast DDS file outlived them."""
    launches = []
    watcher = ShmWatcher(launches)
    watcher.start()
    try:
        yield launches
    finally:
        if has_failed():
            for f in launches:
                print(f"--- {f.run} (run folder {f.dir}) stderr ---\n{read(f.err_path)}")
        problems = []
        for f in launches:
            left = run_processes(f.run)
            f.kill()
            if left:
                problems.append(f"a process of {f.run} outlived the test ({left}, killed now)")
        watcher.done.set()
        watcher.join()
        left = leftovers(watcher, domain)
        if left:
            problems.append(f"abandoned Fast DDS files of the test's runs in /dev/shm ({left}; "
                            f"{len(watcher.names)} files seen in use)")
        remove(left)
        assert not problems, "; ".join(problems)


@pytest.fixture
def launch(fleet, ddsrl, configs, tmp_path, domain):
    """launch(name, config, *args, domain=the test's, wrap=()): `ddsrl launch` of
    deploy/configs/CONFIG as run NAME-t<pid> in tmp_path, in the background, its command line
    after `wrap` (e.g. ip netns exec NS); the fleet fixture cleans it up."""
    def start(name, config, *extra, domain=domain, wrap=()):
        f = Launch(ddsrl, configs, str(tmp_path), name, config, *extra, domain=domain, wrap=wrap)
        fleet.append(f)
        return f
    return start


class DiscoveryServer:
    def __init__(self, port, log_path, proc):
        self.port, self.log_path, self.proc = port, log_path, proc


@pytest.fixture
def discovery_server(fleet, domain, tmp_path):
    """A Fast DDS discovery server on loopback, on a port of this test's own (11900 + domain %
    100); stopped with SIGINT (SIGKILL would leave its shared-memory files behind) before the
    fleet's leftover check."""
    port = 11900 + domain % 100
    log_path = os.path.join(tmp_path, "discovery-server.log")
    with open(log_path, "w") as log:
        proc = subprocess.Popen(["fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p", str(port)],
                                stdout=log, stderr=log)
    try:
        wait_for(lambda: "Server is running" in read(log_path) or proc.poll() is not None, 30,
                 "the discovery server")
        assert proc.poll() is None, f"the discovery server runs: {read(log_path)}"
        yield DiscoveryServer(port, log_path, proc)
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
