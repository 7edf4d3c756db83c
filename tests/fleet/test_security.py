"""DDS Security (README "Security"): `ddsrl security init` and a fleet that runs with it.

test_secured_fleet_learns: a CartPole PPO fleet with --security reaches 475 (test_secured_shards: a
DQN fleet with two replay shards, their own topics in the permissions).

test_handshake_stall: a process whose DDS Security handshakes never end (Fast DDS 2.9's stall,
made on purpose) is restarted with a new participant, and the run still learns.
test_impostors: on a secured fleet's domain and run, participants without the right
credentials try to read and stop it: one with none (ddsrl top, ddsrl control stop, a
hand-started actor), one of another CA, a monitor identity publishing Control, an actor
identity publishing Parameters. Each gets nothing (no Status, no Parameters, no listener for
its stop; the refused writers fail where they are made) and the run goes on, until the
keystore's own `ddsrl control stop` ends it. The secured monitor sees the run: the silence is
security, not a broken test.

test_refused_at_start: an expired certificate, a tampered permissions or governance file, a
certificate of another CA and a key that is not the certificate's are refused before the
process joins, with an error naming the file. test_init_hostile: what `security init` refuses.
"""
import json
import os
import shutil
import signal
import subprocess

import pytest


def init(ddsrl, path, *extra):
    p = subprocess.run([ddsrl, "security", "init", path, *extra], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, f"security init {path}: {p.stderr}"
    return path


def swapped(keystore, dest, role, impostor):
    """A copy of `keystore` whose `role` identity is `impostor`'s certificate, key and permissions
    (what someone holding the impostor's credentials would run as `role`)."""
    shutil.copytree(keystore, dest)
    shutil.rmtree(os.path.join(dest, role))
    shutil.copytree(os.path.join(keystore, impostor), os.path.join(dest, role))
    return dest


def top_run(ddsrl, domain, run, *extra, seconds=4, env=None):
    p = subprocess.run([ddsrl, "top", "--once", "--json", "--seconds", str(seconds), "--domain", str(domain), "--run",
                        run, *extra], capture_output=True, text=True, timeout=60, env=env)
    assert p.returncode == 0, f"ddsrl top: {p.stderr}"
    return json.loads(p.stdout.strip().splitlines()[-1]), p.stderr


def top(ddsrl, domain, run, *extra):
    return top_run(ddsrl, domain, run, *extra)[0]


def processes_seen(snapshot):
    return sum(r.get("processes_heard", 0) for r in snapshot.get("runs", []))


def seen_keys(snapshot):
    return {f"{p['role']}-{p['index']}" for r in snapshot.get("runs", []) for p in r.get("processes", [])}


def control_stop(ddsrl, domain, run, *extra, expect=1, wait=6):
    return subprocess.run([ddsrl, "control", "stop", "--run", run, "--domain", str(domain), "--expect", str(expect),
                           "--wait", str(wait), *extra], capture_output=True, text=True, timeout=60)


@pytest.mark.timeout(240)
def unexpected_rejections(f, replay):
    """The replay's rejections (counters rejected_<why>) but those an actor's restart explains:
    what its killed life left in flight is refused once the roster lists the next life
    (duplicate_sender), and what a learner's killed life still had waiting is superseded by its
    next life's requests (request_superseded). A secured fleet restarts a process whose handshake
    stalled (Fast DDS 2.9, handshake_restarts), so a run may have them."""
    restarts = f.summary.get("restarts", {})
    explained = set()
    if restarts.get("actor", 0) > 0:
        explained.add("rejected_duplicate_sender")
    if restarts.get("learner", 0) > 0:
        explained.add("rejected_request_superseded")
    return {k: v for k, v in replay.items() if k.startswith("rejected_") and v and k not in explained}


def test_secured_fleet_learns(launch, ddsrl, tmp_path):
    keystore = init(ddsrl, str(tmp_path / "keystore"))
    f = launch("secure-learn", "cartpole_ppo.yaml", "--actors", "3", "--security", keystore)
    code = f.finish(200)
    print(json.dumps(f.summary))
    assert code == 0, f"the secured fleet exits 0 (got {code}: {f.summary.get('reason')})"
    assert f.summary.get("target_reached") is True, f"evaluation {f.summary.get('eval_mean')} reaches 475"
    replay = f.processes["replay-0"]["counters"]
    assert set(replay.get("chunks_from", {})) == {"0", "1", "2"}, f"every actor's chunks reached the replay: {replay}"
    assert "rejected" in replay and not unexpected_rejections(f, replay), \
        f"the replay rejected nothing a restart does not explain: {unexpected_rejections(f, replay)} {replay}"


@pytest.mark.timeout(240)
def test_secured_shards(launch, ddsrl, tmp_path):
    # Replay shards' own topics (ddsrl/experience/shard-r, ...) are in the permissions that
    # `security init` writes: a secured sharded fleet learns, each shard hearing its actors.
    keystore = init(ddsrl, str(tmp_path / "keystore"))
    f = launch("secure-shards", "cartpole_dqn.yaml", "--actors", "2", "--set", "fleet.replay_shards=2",
               "--security", keystore)
    code = f.finish(200)
    print(json.dumps(f.summary))
    assert code == 0 and f.summary.get("target_reached") is True, \
        f"the secured sharded fleet reaches 475 (exit {code}: {f.summary.get('reason')})"
    for r in (0, 1):
        replay = f.processes[f"replay-{r}"]["counters"]
        assert set(replay.get("chunks_from", {})) == {str(r)}, f"shard {r} heard actor {r}: {replay}"
        assert "rejected" in replay and not unexpected_rejections(f, replay), (unexpected_rejections(f, replay), replay)
        assert replay.get("size", 0) > 0, replay


@pytest.mark.timeout(240)
def test_handshake_stall(launch, ddsrl, tmp_path, monkeypatch):
    """Fast DDS 2.9 now and then leaves the handshake of two secured participants open for good
    (README "Security"). Here actor-0's first participant never sends a handshake message
    (DDSRL_TEST_STALL_HANDSHAKE): it stays "starting", exits with code 75 after 8 s or the
    launcher, not hearing it, kills it; its restart makes a new handshake and the run learns."""
    keystore = init(ddsrl, str(tmp_path / "keystore"))
    marker = tmp_path / "stalled-once"
    monkeypatch.setenv("DDSRL_TEST_STALL_HANDSHAKE", f"actor-0:{marker}")
    f = launch("secure-stall", "cartpole_ppo.yaml", "--actors", "2", "--security", keystore)
    code = f.finish(200)
    print(json.dumps(f.summary))
    assert marker.exists(), "actor-0's first participant was the stalled one"
    assert code == 0, f"the fleet gets past the stall and exits 0 (got {code}: {f.summary.get('reason')})"
    assert f.summary.get("target_reached") is True, f"evaluation {f.summary.get('eval_mean')} reaches 475"
    assert f.summary["restarts"]["actor"] >= 1, f"actor-0 was restarted: {f.summary['restarts']}"
    log = open(os.path.join(f.dir, "actor-0.log")).read()
    assert "sending no DDS Security handshake message" in log, "the stalled transport says so in the log"
    by_itself = "exiting with code 75" in log
    by_launcher = "killing it to restart it with a new participant" in open(os.path.join(f.dir, "launcher.log")).read()
    assert by_itself or by_launcher, "the stall was seen, by actor-0 or by the launcher"
    replay = f.processes["replay-0"]["counters"]
    assert set(replay.get("chunks_from", {})) == {"0", "1"}, f"both actors' chunks reached the replay: {replay}"


@pytest.mark.timeout(240)
def test_top_joins_again_after_a_stalled_handshake(launch, ddsrl, domain, tmp_path):
    """A secured `ddsrl top` whose participant's handshakes stall (Fast DDS 2.9, made here on
    purpose: its first participant sends no handshake message) would never see the fleet; after
    5 s it joins again with a new participant and sees every process."""
    keystore = init(ddsrl, str(tmp_path / "keystore"))
    f = launch("secure-top", "cartpole_ppo.yaml", "--actors", "2", "--security", keystore, "--set", "eval.every=0",
               "--set", "stop.env_steps=1000000000")
    f.wait_ready(90)
    marker = tmp_path / "top-stalled-once"
    env = dict(os.environ, DDSRL_TEST_STALL_HANDSHAKE=f"top:{marker}")
    snapshot, stderr = top_run(ddsrl, domain, f.run, "--security", keystore, seconds=25, env=env)
    assert marker.exists(), "top's first participant was the stalled one"
    assert "a new participant" in stderr, f"top says it joined again: {stderr[-1000:]}"
    assert processes_seen(snapshot) >= 5, f"top saw the launcher, replay, learner and 2 actors: {seen_keys(snapshot)}"
    stop = control_stop(ddsrl, domain, f.run, "--security", keystore, expect=5, wait=20)
    assert stop.returncode == 0, f"the keystore's own stop was delivered: {stop.stdout} {stop.stderr}"
    assert f.finish(60) == 3


def fleet_without_restarts(launch, name, *args):
    """A fleet (launch(name, *args)) ready without having restarted a process at its start, or
    the third one tried. Fast DDS 2.9 defect (README "Security", known defects): after the
    launcher restarted a secured process whose handshake with the launcher alone had stalled
    while it already worked with the replay and learner, a secured participant that joins
    later may authenticate with the replay and learner and still never get their Status. The
    stall and its restart have tests of their own (fleet_security_handshake_stall); this one
    is about newcomers."""
    for attempt in range(3):
        f = launch(f"{name}{attempt}" if attempt else name, *args)
        f.wait_ready(90)
        restarted = "restarting in" in open(os.path.join(f.dir, "launcher.log")).read()
        if not restarted or attempt == 2:
            return f
        print(f"{f.run} restarted a process at its start: stopped, another fleet tried")
        f.proc.send_signal(signal.SIGINT)
        assert f.finish(60) == 130, f.summary


@pytest.mark.timeout(460)
def test_impostors(launch, ddsrl, configs, domain, tmp_path, wait_for):
    keystore = init(ddsrl, str(tmp_path / "keystore"))
    other = init(ddsrl, str(tmp_path / "other-ca"))
    # No target and a budget it never reaches: it runs until the legitimate stop at the end.
    f = fleet_without_restarts(launch, "secure", "cartpole_ppo.yaml", "--actors", "2", "--security", keystore, "--set",
                               "eval.every=0", "--set", "stop.env_steps=1000000000")
    alive = lambda: f.proc.poll() is None

    # The run's own monitor sees it (so that silence below is security, not a broken test).
    wait_for(lambda: processes_seen(top(ddsrl, domain, f.run, "--security", keystore)) >= 4, 60,
             "the secured monitor to see the fleet")

    # No credentials: its stop finds nobody listening.
    stop = control_stop(ddsrl, domain, f.run)
    assert stop.returncode == 1, f"an unauthenticated stop was delivered: {stop.stdout} {stop.stderr}"
    assert alive(), f"the run goes on after an unauthenticated stop: {f.stderr()[-500:]}"
    # Another CA: authentication fails both ways.
    assert processes_seen(top(ddsrl, domain, f.run, "--security", other)) == 0, "another CA's monitor read Status"
    stop = control_stop(ddsrl, domain, f.run, "--security", other)
    assert stop.returncode == 1, f"another CA's stop was delivered: {stop.stdout} {stop.stderr}"
    assert alive(), "the run goes on after another CA's stop"
    # A monitor identity may not publish Control: its writer is refused where it is created.
    monitor_as_control = swapped(keystore, str(tmp_path / "monitor-as-launcher"), "launcher", "monitor")
    stop = control_stop(ddsrl, domain, f.run, "--security", monitor_as_control)
    assert stop.returncode == 1 and "ddsrl/control" in stop.stderr, f"a monitor published Control: {stop.stderr}"
    assert "is the certificate of the 'monitor' identity, not of 'launcher'" in stop.stderr, \
        f"it warned that the folder holds another role's identity: {stop.stderr}"
    # An actor identity may not publish Parameters: a learner run with it fails at start.
    actor_as_learner = swapped(keystore, str(tmp_path / "actor-as-learner"), "learner", "actor")
    rogue = subprocess.run([ddsrl, "learner", os.path.join(configs, "cartpole_ppo.yaml"), "--run", f.run,
                            "--domain", str(domain), "--index", "5", "--security", actor_as_learner],
                           capture_output=True, text=True, timeout=60)
    assert rogue.returncode == 1 and "ddsrl/parameters" in rogue.stderr and "may not publish" in rogue.stderr, \
        f"an actor identity created a Parameters writer: {rogue.returncode} {rogue.stderr[-500:]}"

    # A hand-started actor without credentials: no Parameters reach it, none of its chunks the
    # replay; top without credentials sees it alone (top works, security keeps the fleet out).
    log = open(tmp_path / "rogue-actor.log", "w")
    actor = subprocess.Popen([ddsrl, "actor", os.path.join(configs, "cartpole_ppo.yaml"), "--run", f.run, "--domain",
                              str(domain), "--index", "9"], stdout=log, stderr=log)
    try:
        keys = wait_for(lambda: seen_keys(top(ddsrl, domain, f.run)), 120,
                    "top without credentials to see the rogue actor")
        assert keys == {"actor-9"}, f"a participant without credentials read the fleet's Status: {keys}"
        # The fleet publishes 50 more versions meanwhile.
        version = lambda: max([int(r["policy_version"]) for r in f.metrics()] or [0])
        v0 = version()
        wait_for(lambda: version() >= v0 + 50, 120, "50 more parameter versions")
        assert alive() and actor.poll() is None, "the run and the unauthenticated actor are still running"
        # The legitimate stop: `ddsrl control` with the keystore's launcher identity is obeyed.
        # Every one of the fleet's 5 Control readers (launcher, replay, learner, 2 actors).
        stop = control_stop(ddsrl, domain, f.run, "--security", keystore, expect=5, wait=20)
        assert stop.returncode == 0, f"the keystore's own stop was delivered: {stop.stdout} {stop.stderr}"
        code = f.finish(60)
    finally:
        # SIGTERM: it leaves no Fast DDS files behind (SIGKILL would).
        actor.terminate()
        try:
            actor.wait(timeout=20)
        except subprocess.TimeoutExpired:
            actor.kill()
            actor.wait()
        log.close()
    print(json.dumps(f.summary))
    assert code == 3, f"stopped from outside, by the legitimate stop (got {code}: {f.summary.get('reason')})"
    assert f.summary.get("stopped_by"), f"who stopped it is said: {f.summary}"
    replay = f.processes["replay-0"]["counters"]
    assert set(replay.get("chunks_from", {})) == {"0", "1"}, f"only the fleet's actors reached the replay: {replay}"
    assert "rejected" in replay and not unexpected_rejections(f, replay), \
        f"the replay rejected nothing a restart does not explain: {unexpected_rejections(f, replay)} {replay}"
    rogue_log = open(tmp_path / "rogue-actor.log").read()
    assert "parameters version" not in rogue_log, f"Parameters reached an unauthenticated actor: {rogue_log[-500:]}"


def role(ddsrl, configs, domain, keystore, *extra):
    return subprocess.run([ddsrl, "actor", os.path.join(configs, "cartpole_ppo.yaml"), "--run", "refused", "--domain",
                           str(domain), "--security", keystore, *extra], capture_output=True, text=True, timeout=60)


@pytest.mark.timeout(200)
def test_refused_at_start(ddsrl, configs, domain, tmp_path):
    good = init(ddsrl, str(tmp_path / "good"))
    other = init(ddsrl, str(tmp_path / "other"))
    expired = init(ddsrl, str(tmp_path / "expired"), "--days", "30", "--backdate", "60")
    cases = []
    cases.append(("expired", expired, os.path.join(expired, "actor", "cert.pem"), "expired"))
    tampered = str(tmp_path / "tampered-permissions")
    shutil.copytree(good, tampered)
    path = os.path.join(tampered, "actor", "permissions.p7s")
    text = open(path).read()
    # Grant the actor Parameters as well, keeping the old signature.
    open(path, "w").write(text.replace("<topic>ddsrl/experience</topic>",
                                       "<topic>ddsrl/experience</topic><topic>ddsrl/parameters</topic>", 1))
    assert open(path).read() != text
    cases.append(("tampered permissions", tampered, path, "does not verify"))
    governance = str(tmp_path / "tampered-governance")
    shutil.copytree(good, governance)
    path = os.path.join(governance, "governance.p7s")
    text = open(path).read()
    open(path, "w").write(text.replace("<allow_unauthenticated_participants>false", "<allow_unauthenticated_participants>true", 1))
    assert open(path).read() != text
    cases.append(("tampered governance", governance, path, "does not verify"))
    foreign = swapped(good, str(tmp_path / "foreign-cert"), "actor", "actor")
    shutil.copy(os.path.join(other, "actor", "cert.pem"), os.path.join(foreign, "actor", "cert.pem"))
    cases.append(("another CA's certificate", foreign, os.path.join(foreign, "actor", "cert.pem"), "does not verify"))
    wrong_key = swapped(good, str(tmp_path / "wrong-key"), "actor", "actor")
    shutil.copy(os.path.join(good, "learner", "key.pem"), os.path.join(wrong_key, "actor", "key.pem"))
    cases.append(("another identity's key", wrong_key, os.path.join(wrong_key, "actor", "key.pem"), "is not the key"))
    # Signed by the right CA, but granting the learner: Fast DDS would refuse the participant
    # with no file named (and the launcher restarted the actor until it gave up).
    wrong_grant = swapped(good, str(tmp_path / "wrong-permissions"), "actor", "actor")
    shutil.copy(os.path.join(good, "learner", "permissions.p7s"), os.path.join(wrong_grant, "actor", "permissions.p7s"))
    cases.append(("another identity's permissions", wrong_grant, os.path.join(wrong_grant, "actor", "permissions.p7s"),
                  "grants nothing to this folder's certificate (CN=ddsrl-actor)"))
    for what, keystore, named, reason in cases:
        p = role(ddsrl, configs, domain, keystore)
        assert p.returncode == 1, f"{what}: refused at start (got {p.returncode}): {p.stderr[-400:]}"
        assert named in p.stderr and reason in p.stderr, f"{what}: the error names {named} ({reason}): {p.stderr[-400:]}"
    # The launcher checks every identity before a process starts.
    p = subprocess.run([ddsrl, "launch", os.path.join(configs, "cartpole_ppo.yaml"), "--run", "refused-launch",
                        "--domain", str(domain), "--run-dir", str(tmp_path / "run"), "--security", expired],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "cert.pem" in p.stderr and "expired" in p.stderr, p.stderr[-400:]
    # Refused before its run folder was written: a retry into it needs no --overwrite.
    assert not (tmp_path / "run").exists(), f"a refused launch wrote {os.listdir(tmp_path / 'run')}"
    p = subprocess.run([ddsrl, "launch", os.path.join(configs, "cartpole_ppo.yaml"), "--run", "refused-launch",
                        "--domain", str(domain), "--run-dir", str(tmp_path / "run"), "--security", wrong_grant],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "actor/permissions.p7s: grants nothing" in p.stderr, p.stderr[-400:]
    assert not (tmp_path / "run").exists(), "refused before anything started"
    # A role folder copied from another role authenticates (the CA signed it) but has only that
    # role's permissions: the launcher refuses it before a process starts (it would restart
    # the actor until it gave up), naming the folder and whose identity it holds.
    copied = swapped(good, str(tmp_path / "actor-is-monitor"), "actor", "monitor")
    p = subprocess.run([ddsrl, "launch", os.path.join(configs, "cartpole_ppo.yaml"), "--run", "refused-copied",
                        "--domain", str(domain), "--run-dir", str(tmp_path / "run-copied"), "--security", copied],
                       capture_output=True, text=True, timeout=60)
    named = os.path.join(copied, "actor", "cert.pem")
    assert p.returncode == 1 and f"{named}: is the certificate of the 'monitor' identity, not of 'actor'" in p.stderr, \
        p.stderr[-400:]
    assert not (tmp_path / "run-copied").exists(), "no process was started, no run folder written"
    # By hand, such a folder warns and its permissions decide: a monitor's may not publish
    # Control. Fast DDS's own error lines go to stderr with ours, never to stdout (a command's
    # output: `top --once --json` prints its one JSON object there).
    as_launcher = swapped(good, str(tmp_path / "launcher-is-monitor"), "launcher", "monitor")
    p = subprocess.run([ddsrl, "control", "stop", "--run", "refused", "--domain", str(domain), "--wait", "0.5",
                        "--security", as_launcher], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "is the certificate of the 'monitor' identity, not of 'launcher'" in p.stderr, p.stderr
    assert "may not publish" in p.stderr and "] Fast DDS [SECURITY] ddsrl/control topic not found" in p.stderr, p.stderr
    assert p.stdout == "", f"nothing on stdout: {p.stdout!r}"


@pytest.mark.timeout(120)
def test_init_hostile(ddsrl, tmp_path):
    existing = tmp_path / "exists"
    existing.mkdir()
    p = subprocess.run([ddsrl, "security", "init", str(existing)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "exists" in p.stderr and "never overwritten" in p.stderr, p.stderr
    assert os.listdir(existing) == [], "nothing was written into it"
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    p = subprocess.run([ddsrl, "security", "init", str(not_a_folder / "ks")], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and str(not_a_folder) in p.stderr, p.stderr
    # A folder nobody can create in (even root: /proc).
    p = subprocess.run([ddsrl, "security", "init", "/proc/ddsrl-keystore"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "/proc" in p.stderr, p.stderr
    # No openssl: the step and the missing command are named, and nothing is left behind.
    p = subprocess.run([ddsrl, "security", "init", str(tmp_path / "ks")], capture_output=True, text=True, timeout=60,
                       env={**os.environ, "PATH": "/nonexistent"})
    assert p.returncode == 1 and "openssl" in p.stderr, p.stderr
    assert [n for n in os.listdir(tmp_path) if n.startswith(".ks") or n == "ks"] == [], os.listdir(tmp_path)
    # A good one: the keys are private, the rest readable.
    ks = init(ddsrl, str(tmp_path / "ok"))
    assert oct(os.stat(os.path.join(ks, "actor", "key.pem")).st_mode & 0o777) == "0o600"
    assert oct(os.stat(os.path.join(ks, "private")).st_mode & 0o777) == "0o700"
    for r in ("launcher", "replay", "learner", "actor", "monitor"):
        for name in ("cert.pem", "key.pem", "permissions.p7s", "permissions.xml"):
            assert os.path.exists(os.path.join(ks, r, name)), f"{r}/{name}"
