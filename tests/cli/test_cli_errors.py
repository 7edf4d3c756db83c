"""The ddsrl command line as a user meets it: exit codes and messages for bad input.

By hand: /usr/bin/python3 -m pytest tests/cli/test_cli_errors.py --ddsrl build/ddsrl
"""
import fcntl
import json
import os
import signal
import subprocess
import time

import pytest

pytestmark = pytest.mark.timeout(90)


@pytest.fixture
def run(ddsrl):
    def run(args, stdin=""):
        return subprocess.run([ddsrl] + args, input=stdin, capture_output=True, text=True, timeout=60)
    return run


def test_bench_unknown_env_id(run):
    r = run(["env", "bench", "--env", "NoSuch-v0", "--seconds", "0.01"])
    assert r.returncode != 0, "bench with an unknown id exits non-zero"
    assert "CartPole-v1" in r.stderr, f"the unknown-id error lists the valid ids: {r.stderr!r}"


def test_bench_bad_env_option(run):
    r = run(["env", "bench", "--env", "ReactionDiffusion-v0", "--set", "n=-5", "--seconds", "0.01"])
    assert r.returncode != 0 and "n=-5" in r.stderr, f"a bad option is named: {r.stderr!r}"


def test_bench_zero_envs(run):
    r = run(["env", "bench", "--envs", "0"])
    assert r.returncode != 0, "--envs 0 is refused"


def test_trace_bad_line(run):
    r = run(["env", "trace"], stdin='{"env": "CartPole-v1", "state": [0,0,0,0], "actions": [5]}\n')
    assert r.returncode != 0, "trace exits non-zero on a bad line"
    assert "line 1" in r.stderr, f"trace names the line: {r.stderr!r}"


def test_bench_json(run):
    r = run(["env", "bench", "--env", "CartPole-v1", "--envs", "4", "--seconds", "0.05", "--repeats", "1", "--json"])
    assert r.returncode == 0, f"bench runs: {r.stderr!r}"
    last = json.loads(r.stdout.strip().splitlines()[-1])
    assert last["env"] == "CartPole-v1" and last["steps_per_second"] > 0, f"bench --json: {last}"


def test_env_list(run):
    r = run(["env", "list"])
    assert r.returncode == 0 and "ReactionDiffusion-v0" in r.stdout, f"env list: {r.stdout!r} {r.stderr!r}"


# A config with an error: (the YAML, the command, what stderr names); {file} is the config's path.
CONFIG_ERRORS = [
    pytest.param("env: CartPole-v1\nalgorithm: ppo\nppo:\n  epochs: many\n", "train",
                 ["{file}:4: ppo.epochs: expected an integer"], id="train-bad-value-names-file-line-key"),
    pytest.param("env: CartPole-v1\nalgorithm: ppo\nppo:\n  epochz: 3\n", "train",
                 ["ppo.epochz: unknown key", "epochs"], id="train-unknown-key-names-valid-ones"),
    pytest.param("env: Pendulum-v1\nalgorithm: dqn\n", "train",
                 ["discrete action space"], id="train-dqn-on-a-box"),
    pytest.param("env: Pendulum-v1\nalgorithm: dqn\n", "eval",
                 ["not a ddsrl snapshot file"], id="eval-of-a-non-checkpoint"),
    # 65,536 vector steps of 4,096 envs: a chunk of 268 M steps (12 GB) the replay would refuse.
    pytest.param("env: CartPole-v1\nalgorithm: dqn\nenvs: 4096\nfleet:\n  actors: 1\n  chunk_steps: 65536\n",
                 "train", ["fleet.chunk_steps x envs per actor is 268435456 steps"], id="train-chunk-beyond-the-replay"),
    # An on-policy actor sends its rollout as one chunk: 1,024 vector steps of 4,096 envs (or of
    # 2,048 per actor) is more than the replay takes in one, refused before anything starts.
    pytest.param("env: CartPole-v1\nalgorithm: ppo\nenvs: 4096\nfleet:\n  actors: 1\nppo:\n  n_steps: 1024\n",
                 "train", ["ppo.n_steps x envs per actor (envs / fleet.actors) is 4194304 steps per rollout",
                           "(1048576)"], id="train-rollout-beyond-the-replay"),
    pytest.param("env: CartPole-v1\nalgorithm: reinforce\nfleet:\n  actors: 2\n  envs_per_actor: 2048\n"
                 "reinforce:\n  n_steps: 513\n",
                 "launch", ["reinforce.n_steps x envs per actor (fleet.envs_per_actor) is 1050624 steps per rollout"],
                 id="launch-rollout-beyond-the-replay"),
    # Imitation through the fleet: the expert is built before anything runs (`launch` refuses the
    # same way, before it starts a process, but after it made the run folder).
    pytest.param("env: Pendulum-v1\nalgorithm: imitation\nimitation:\n  expert: lqr\n", "train",
                 ["{file}: imitation.expert: controller lqr: none for Pendulum-v1"], id="train-imitation-expert-the-env-has-not"),
    pytest.param("env: CartDoublePole-v0\nalgorithm: imitation\nimitation:\n  expert: /nonexistent/expert.bin\n",
                 "train", ["{file}: imitation.expert: /nonexistent/expert.bin"], id="train-imitation-expert-unreadable"),
    pytest.param("env: CartDoublePole-v0\nalgorithm: imitation\nimitation:\n  beta: .nan\n", "launch",
                 ["{file}:4: imitation.beta"], id="launch-imitation-beta-nan"),
    pytest.param("env: CartPole-v1\nalgorithm: imitation\nimitation:\n  method: dart\n  expert: demo\n  noise: 2\n",
                 "train", ["imitation.noise is a probability on a discrete action space"],
                 id="train-imitation-discrete-noise-above-one"),
]


@pytest.mark.parametrize("yaml, command, expected", CONFIG_ERRORS)
def test_config_error(run, tmp_path, yaml, command, expected):
    bad = str(tmp_path / "bad.yaml")
    with open(bad, "w") as f:
        f.write(yaml)
    r = run([command, bad])
    assert r.returncode != 0, f"ddsrl {command} of a bad config exits non-zero: {r.stderr!r}"
    for text in expected:
        assert text.format(file=bad) in r.stderr, f"the error names {text.format(file=bad)!r}: {r.stderr!r}"


# The fleet's QoS files: one that does not load, or lacks a profile, is an error naming the
# file and the profile; nothing is started.
@pytest.fixture
def qos_text(source):
    with open(os.path.join(source, "deploy", "qos", "default.xml")) as f:
        return f.read()


@pytest.fixture
def preset(configs):
    return os.path.join(configs, "cartpole_ppo.yaml")


@pytest.mark.parametrize("role", ["replay", "launch", "bench-transport"])
def test_qos_lacking_profile(run, tmp_path, qos_text, preset, domain, role):
    lacking = str(tmp_path / "lacking.xml")
    with open(lacking, "w") as f:
        f.write(qos_text.replace('profile_name="ddsrl.parameters.reader"', 'profile_name="renamed.parameters.reader"'))
    args = {"replay": ["replay", preset, "--domain", str(domain)],
            "launch": ["launch", preset, "--run-dir", str(tmp_path / "run")],
            "bench-transport": ["bench", "transport", "--seconds", "0.1"]}[role]
    r = run(args + ["--qos", lacking])
    assert r.returncode != 0 and lacking in r.stderr and "ddsrl.parameters.reader" in r.stderr, \
        f"{args[0]} names the file and the missing profile: {r.stderr[-300:]!r}"


def test_qos_does_not_load(run, tmp_path, qos_text, preset, domain):
    broken = str(tmp_path / "broken.xml")
    with open(broken, "w") as f:
        f.write(qos_text[: len(qos_text) // 2])
    r = run(["actor", preset, "--qos", broken, "--domain", str(domain)])
    assert r.returncode != 0 and broken in r.stderr, f"an XML file that does not load is named: {r.stderr[-300:]!r}"


def test_fleet_refuses_what_it_cannot_run(run, tmp_path):
    config = str(tmp_path / "dqn_on_a_box.yaml")
    with open(config, "w") as f:
        f.write("env: Pendulum-v1\nalgorithm: dqn\n")
    r = run(["launch", config, "--run-dir", str(tmp_path / "run2")])
    assert r.returncode != 0 and "discrete action space" in r.stderr, f"refused before any process starts: {r.stderr!r}"
    assert not os.path.exists(tmp_path / "run2" / "replay.log"), "no process was started"
    with open(config, "w") as f:
        f.write("env: CartPole-v1\nalgorithm: ppo\nfleet:\n  pacing_window: -1\n")
    r = run(["launch", config, "--run-dir", str(tmp_path / "run3")])
    assert r.returncode != 0 and "fleet.pacing_window" in r.stderr, f"a bad fleet key is named: {r.stderr!r}"


def test_unknown_subcommand(run):
    r = run(["no-such-command"])
    assert r.returncode != 0, "an unknown subcommand exits non-zero"


def test_usage_errors_exit_64_and_help_lists_the_statuses(run):
    for args in (["launch", "--no-such-option"], ["train"], ["eval", "--episodes", "0"], ["top", "--json"],
                 ["--log-level", "loud", "env", "list"]):
        r = run(args)
        assert r.returncode == 64, f"ddsrl {' '.join(args)}: the command line's error exits 64 ({r.returncode}): {r.stderr!r}"
    r = run(["--help"])
    assert r.returncode == 0
    for status in ("0 ", "1 ", "2 ", "3 ", "64 ", "130 "):
        assert f"\n  {status}" in r.stdout, f"ddsrl --help documents exit status {status.strip()}: {r.stdout[-900:]}"


def test_train_writes_the_run_folder_of_launch(run, tmp_path, configs):
    folder = tmp_path / "run"
    r = run(["--log-level", "warning", "train", "cartpole_ppo", "--set", "stop.env_steps=2048", "--set",
             "eval.episodes=2", "--run-dir", str(folder), "--json"])
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    assert summary["run_dir"] == str(folder) and summary["env_steps"] >= 2048
    for name in ("config.yaml", "metrics.csv", "evaluations.csv", "learner_metrics.csv", "status.json",
                 "summary.json", "policy.bin", "train.log"):
        assert (folder / name).exists(), f"the run folder has {name}"
    head = (folder / "metrics.csv").read_text().splitlines()[0]
    assert head.startswith("seconds,env_steps,steps_per_second,episodes,mean_return_100,eval_mean"), head
    assert "[info]" not in r.stderr, f"--log-level warning drops info lines: {r.stderr!r}"
    # Every line of the command's log: timestamp, who, level.
    for line in (folder / "train.log").read_text().splitlines():
        assert line.startswith("[20") and "] [train] [" in line, f"a log line with time, role and level: {line!r}"
    evaluations = (folder / "evaluations.csv").read_text().splitlines()
    assert len(evaluations) >= 2, "the final evaluation is in evaluations.csv"
    # A second train into it is refused, as a launch is, unless --overwrite replaces the run.
    again = ["--log-level", "warning", "train", "cartpole_ppo", "--set", "stop.env_steps=2048", "--set",
             "eval.episodes=2", "--run-dir", str(folder)]
    before = (folder / "metrics.csv").read_text()
    r = run(again)
    assert r.returncode == 1 and "holds a run already (--overwrite replaces it)" in r.stderr, r.stderr[-300:]
    assert (folder / "metrics.csv").read_text() == before, "the old run's files are untouched"
    r = run([*again, "--overwrite"])
    assert r.returncode == 0 and not (folder / "train.log").read_text().count("CartPole-v1 ppo, seed 1") > 1, r.stderr


def test_presets_by_name_and_config_errors(run, tmp_path):
    r = run(["train", "no_such_preset", "--run-dir", str(tmp_path / "x")])
    assert r.returncode == 64 and "no_such_preset" in r.stderr, r.stderr


@pytest.mark.parametrize("sets, expected", [
    (["ppo.epochs=many"], "cartpole_ppo.yaml (--set ppo.epochs=many): ppo.epochs: expected an integer"),
    (["ppo={epochs: 0}"], "cartpole_ppo.yaml (--set ppo={epochs: 0}): ppo.epochs: 0 is out of range"),
    (["policy.hiden=[8]"], "(--set policy.hiden=[8]): policy.hiden: unknown key"),
    # Set for the run, but the run's algorithm is another: unused, and said so.
    (["sac.action_bias=false"], "(--set sac.action_bias): this run's algorithm is ppo, so the sac section is not used"),
    (["sac.action_bias=false", "algorithm=td3"], "this run's algorithm is td3, so the sac section is not used"),
    # gSDE: for ppo's box policies only, and a draw every n >= 1 steps (or -1).
    (["policy.sde=true"], "policy.sde (gSDE) needs a box action space (CartPole-v1)"),
    (["policy.sde=true", "algorithm=a2c"], "policy.sde: gSDE exploration is built for ppo (without ppo.vtrace) only, not a2c"),
    (["policy.sde=true", "ppo.vtrace=true"], "built for ppo (without ppo.vtrace) only, not ppo with ppo.vtrace"),
    (["policy.sde=true", "policy.sde_sample_freq=0"], "policy.sde_sample_freq is 0: steps between noise draws"),
    (["policy.sde_sample_freq=4"], "(--set policy.sde_sample_freq): policy.sde is false, so policy.sde_sample_freq is not used"),
], ids=["bad-value", "inside-a-set-mapping", "unknown-key", "other-algorithm", "other-algorithm-after-switch",
        "sde-discrete", "sde-other-algorithm", "sde-vtrace", "sde-freq-0", "sde-freq-without-sde"])
def test_set_errors_name_the_override(run, tmp_path, preset, sets, expected):
    r = run(["train", preset, "--run-dir", str(tmp_path / "x"), *[a for s in sets for a in ("--set", s)]])
    assert r.returncode != 0 and expected in r.stderr, r.stderr[-500:]
    assert ".yaml:1:" not in r.stderr, f"no line of the file is blamed for an override: {r.stderr[-500:]}"
    assert not (tmp_path / "x").exists(), "nothing was started or written"


def test_set_for_the_algorithm_switched_to_is_used(run, tmp_path, preset):
    # Switching algorithm and setting the new one's section is what --set is for.
    r = run(["train", preset, "--run-dir", str(tmp_path / "x"), "--set", "algorithm=a2c", "--set", "a2c.n_steps=0"])
    assert r.returncode != 0 and "(--set a2c.n_steps=0): a2c.n_steps: 0 is out of range" in r.stderr, r.stderr[-500:]


@pytest.mark.parametrize("name", ["*", "c?rtpole*", "[a-z]*", "../../x", "a/b", ".hidden", "-dash", "x" * 65, "x" * 100000],
                         ids=lambda n: n if len(n) < 70 else f"{len(n)} characters")
def test_run_names_that_are_wildcards_or_paths_are_refused(run, tmp_path, preset, name, domain):
    # Run names are DDS partitions (which match wildcards) and folders under runs/.
    for command in (["launch", preset, "--run", name, "--run-dir", str(tmp_path / "run")],
                    ["replay", preset, "--run", name, "--domain", str(domain)],
                    ["control", "stop", "--run", name, "--domain", str(domain), "--wait", "0.1"],
                    ["top", "--once", "--run", name, "--domain", str(domain), "--seconds", "0.1"]):
        r = run(command)
        # A command line's fault (64), quoting a hostile name by its start only.
        assert r.returncode == 64 and "run name" in r.stderr, f"{command[0]} --run {name!r}: {r.stderr[-300:]!r}"
        assert len(r.stderr) < 400, f"{command[0]}: the name is not echoed whole: {len(r.stderr)} characters"
    assert not (tmp_path / "run").exists(), "nothing was started or written"


def test_domains_the_transport_cannot_serve_are_refused(run, tmp_path, preset):
    for domain in ("232", "300", "-1"):
        r = run(["launch", preset, "--domain", domain, "--run-dir", str(tmp_path / "run")])
        assert r.returncode != 0 and "domain" in r.stderr.lower(), f"--domain {domain}: {r.stderr[-300:]!r}"
        # Every command that takes a domain takes the same range.
        for command in (["top", "--once", "--seconds", "0.1"], ["control", "stop", "--run", "r", "--wait", "0.1"],
                        ["bench", "transport", "--seconds", "0.1"], ["replay", preset]):
            r = run([*command, "--domain", domain])
            assert r.returncode == 64 and "domain" in r.stderr.lower(), f"{command[0]} --domain {domain}: {r.stderr!r}"
    # 231 can serve a few participants, not 200 actors: refused before anything starts.
    r = run(["launch", preset, "--domain", "231", "--actors", "200", "--run-dir", str(tmp_path / "run")])
    assert r.returncode != 0 and "65535" in r.stderr, f"a domain too high for 200 actors: {r.stderr[-300:]!r}"
    assert not (tmp_path / "run" / "replay.log").exists(), "nothing was started"


def test_a_run_folder_that_holds_a_run_is_refused(run, tmp_path, preset, domain):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "config.yaml").write_text("env: CartPole-v1\n")
    (folder / "metrics.csv").write_text("seconds,env_steps\n1,100\n")
    # A train's folder (no run.json): only --overwrite is offered, --resume could not continue it.
    r = run(["launch", preset, "--run-dir", str(folder), "--domain", str(domain)])
    assert r.returncode != 0 and "not a launch's" in r.stderr and "--overwrite" in r.stderr, r.stderr[-300:]
    (folder / "run.json").write_text("{}")
    r = run(["launch", preset, "--run-dir", str(folder), "--domain", str(domain)])
    assert r.returncode != 0 and "--resume" in r.stderr and "--overwrite" in r.stderr, r.stderr[-300:]
    assert (folder / "metrics.csv").read_text() == "seconds,env_steps\n1,100\n", "the old run's files are untouched"
    for extra in (["--set", "stop.env_steps=5"], ["--actors", "2"], ["--domain", "7"], ["--overwrite"],
                  ["--security", str(tmp_path)]):
        r = run(["launch", "--resume", str(folder), *extra])
        assert r.returncode == 64 and extra[0] in r.stderr, f"--resume with {extra}: refused, not ignored: {r.stderr[-300:]!r}"
    # A live run's folder (its launcher holds RUN/.lock) is neither replaced nor resumed.
    with open(folder / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        lock.write("4242")
        lock.flush()
        for command in (["launch", preset, "--run-dir", str(folder), "--overwrite", "--domain", str(domain)],
                        ["launch", "--resume", str(folder)]):
            r = run(command)
            assert r.returncode == 1 and "in use by process 4242" in r.stderr, f"{command}: {r.stderr[-300:]!r}"
            assert (folder / "metrics.csv").read_text() == "seconds,env_steps\n1,100\n", "nothing was cleared"
    r = run(["launch", "--resume", str(tmp_path / "nothing-here")])
    assert r.returncode != 0 and "run.json" in r.stderr, f"--resume of a folder without a run: {r.stderr[-300:]!r}"


@pytest.mark.parametrize("path", ["/tmp/x", "../x", "a/../../x", "", "./x", "ck\x01", "x" * 200])
def test_checkpoint_paths_outside_the_run_folder_are_refused_before_sending(run, path, domain):
    # A checkpoint is written under RUN/checkpoints by the processes themselves; ddsrl control
    # refuses anything else up front (and so would every process).
    r = run(["control", "checkpoint", "--path", path, "--run", "x", "--domain", str(domain), "--wait", "0.1"])
    assert r.returncode == 64 and "path" in r.stderr.lower(), f"--path {path!r}: {r.returncode} {r.stderr[-300:]!r}"
    assert "listening" not in r.stderr, "refused before waiting for any process"


# NaN passes CLI::Range (every comparison with it is false): each number option refuses it.
@pytest.mark.parametrize("args", [
    ["env", "bench", "--env", "CartPole-v1", "--seconds", "nan"],
    ["bench", "nn", "--seconds", "nan"],
    ["bench", "transport", "--seconds", "nan"],
    ["bench", "wire", "--link-gbps", "nan"],
    ["top", "--once", "--seconds", "nan"],
    ["control", "stop", "--run", "r", "--wait", "nan"],
    ["control", "stop", "--run", "r", "--wait", "inf"],
    ["control", "stop", "--run", "r", "--expect", "-1"],
], ids=lambda a: " ".join(a[:2] + a[-2:]))
def test_numbers_refuse_nan_and_out_of_range(run, args):
    r = run(args)
    assert r.returncode != 0 and args[-2] in r.stderr, f"{' '.join(args)}: {r.returncode} {r.stderr!r}"


def _until(condition, seconds, what):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.02)
    raise TimeoutError(f"no {what} within {seconds} s")


def _catches(pid, *signals):
    """Whether process `pid` has handlers for every one of `signals` (/proc's SigCgt mask)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            mask = int(next(l for l in f if l.startswith("SigCgt:")).split()[1], 16)
    except (OSError, StopIteration):
        return False
    return all(mask & (1 << (s - 1)) for s in signals)


def _interrupted(command, ready, what, sig):
    """Starts `command`, sends it `sig` once ready(pid) holds (20 s at most) and returns its
    (returncode, stdout, stderr), within 30 s of the signal."""
    p = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _until(lambda: ready(p.pid), 20, what)
        p.send_signal(sig)
        out, err = p.communicate(timeout=30)
    finally:
        p.kill()
        p.wait()
    return p.returncode, out, err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_commands_exit_130(ddsrl, domain, sig):
    # The help's exit statuses: 130 for SIGINT or SIGTERM. eval polls no stop flag: SIGTERM
    # ends it with 130 (not by the signal, 143), SIGINT by the signal, which a shell shows as
    # 130 and which ends a script's loop on Ctrl-C. top --once polls one, exits 130 and still
    # prints what it heard.
    code, out, err = _interrupted([ddsrl, "eval", "--controller", "mpc", "--env", "Pendulum-v1", "--episodes", "100000"],
                                  lambda pid: _catches(pid, signal.SIGTERM), "eval's SIGTERM handler", sig)
    expected = 130 if sig == signal.SIGTERM else -signal.SIGINT
    assert code == expected, f"eval interrupted by {sig.name}: {code} {err[-300:]!r}"
    started = time.monotonic()
    # Its participant's threads start after its stop flag's handlers are in place.
    code, out, err = _interrupted([ddsrl, "top", "--once", "--json", "--seconds", "60", "--domain", str(domain)],
                                  lambda pid: len(os.listdir(f"/proc/{pid}/task")) > 2, "top's DDS participant", sig)
    assert code == 130, f"top --once interrupted by {sig.name}: {code} {err[-300:]!r}"
    assert time.monotonic() - started < 35, "it ended when interrupted, not after its 60 s"
    assert "runs" in json.loads(out.strip().splitlines()[-1]), f"what it heard is still printed: {out!r}"
    # bench transport stops the fleet it started and gives no result: 130 too (143 is launch's
    # "resumable" alone).
    code, out, err = _interrupted([ddsrl, "bench", "transport", "--seconds", "60", "--json", "--domain", str(domain)],
                                  lambda pid: _catches(pid, signal.SIGINT, signal.SIGTERM)
                                  and len(os.listdir(f"/proc/{pid}/task")) > 2, "bench's DDS participant", sig)
    assert code == 130, f"bench transport interrupted by {sig.name}: {code} {err[-300:]!r}"
    assert "no result" in err and out.strip() == "", f"nothing measured is printed as a result: {out[-300:]!r}"
