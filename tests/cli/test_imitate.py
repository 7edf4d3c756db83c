"""`ddsrl imitate` end to end, and the errors of imitation and planning controllers a user meets.

The learning case runs DAgger from the LQR expert on CartDoublePole-v0 (the preset, with a
smaller label budget; about 2 s), checks the summary, and that the saved policy is a
core::Model that `ddsrl eval` judges alike; then a behaviour-cloning run takes that saved
policy as its expert.

By hand: /usr/bin/python3 -m pytest tests/cli/test_imitate.py --ddsrl build/ddsrl
"""
import json
import os
import subprocess

import pytest

pytestmark = pytest.mark.timeout(150)


def last_json(text):
    lines = text.strip().splitlines()
    assert lines, "the command printed no JSON summary"
    return json.loads(lines[-1])


@pytest.fixture
def run(ddsrl):
    def run(args):
        return subprocess.run([ddsrl] + args, capture_output=True, text=True, timeout=120)
    return run


def test_imitate_dagger_then_bc_from_the_saved_policy(run, configs, tmp_path):
    preset = os.path.join(configs, "cart_double_pole_imitation.yaml")
    policy = str(tmp_path / "dagger.bin")
    r = run(["imitate", preset, "--set", "imitation.method=dagger", "--set", "imitation.labels=600",
             "--set", "imitation.rounds=6", "--seed", "1", "--out", policy, "--json"])
    assert r.returncode == 0, f"ddsrl imitate exited {r.returncode}:\n{r.stderr}"
    summary = last_json(r.stdout)
    print(json.dumps(summary))
    assert summary["method"] == "dagger" and summary["expert"] == "lqr" and summary["labels"] == 600
    rounds = summary["rounds"]
    assert [x["labels"] for x in rounds] == [100, 200, 300, 400, 500, 600], rounds
    assert summary["expert_eval_mean"] == 1000.0, "the LQR expert balances every evaluation episode"
    assert summary["zero_eval_mean"] < 200, "the zero action does not balance"
    assert summary["eval_mean"] >= 950, f"DAgger with 600 labels balances: {summary}"
    assert rounds[-1]["score"] >= 0.95 and rounds[0]["score"] < rounds[-1]["score"], rounds

    evaluation = run(["eval", policy, "--episodes", "20", "--json"])
    assert evaluation.returncode == 0, f"ddsrl eval of the imitation policy failed:\n{evaluation.stderr}"
    again = last_json(evaluation.stdout)
    assert again["env"] == "CartDoublePole-v0" and again["eval_mean"] >= 950, again

    # The saved policy as the expert of behaviour cloning.
    r = run(["imitate", preset, "--set", "imitation.method=bc", "--set", f"imitation.expert={policy}",
             "--set", "imitation.labels=400", "--set", "imitation.rounds=2", "--json"])
    assert r.returncode == 0, f"imitation from a policy file failed:\n{r.stderr}"
    from_file = last_json(r.stdout)
    assert from_file["expert"] == policy and from_file["expert_eval_mean"] >= 950, from_file


def test_dart_reports_its_noise(run, configs):
    preset = os.path.join(configs, "cart_double_pole_imitation.yaml")
    r = run(["imitate", preset, "--set", "imitation.method=dart", "--set", "imitation.labels=400",
             "--set", "imitation.rounds=4", "--set", "imitation.noise=2.0", "--set", "eval.episodes=2", "--json"])
    assert r.returncode == 0, r.stderr
    rounds = last_json(r.stdout)["rounds"]
    assert rounds[0]["noise"] == [2.0] and rounds[1]["noise"] == [2.0], \
        "rounds 0 and 1 inject the configured noise (the learner's error is first measured on round 1)"
    assert all(len(x["noise"]) == 1 and x["noise"][0] >= 0 for x in rounds), rounds
    assert rounds[2]["noise"] != [2.0] and rounds[3]["noise"] != [2.0], "later rounds take the learner's error"


# A config with an error: (the YAML, what stderr names); {file} is the config's path.
IMITATION_ERRORS = [
    pytest.param("env: Pendulum-v1\nimitation:\n  method: gail\n", ["{file}:3: imitation.method", "bc, dagger, dart"],
                 id="unknown-method"),
    pytest.param("env: Pendulum-v1\nimitation:\n  expert: oracle\n", ["imitation.expert", "'oracle'", "mpc"],
                 id="unknown-expert"),
    pytest.param("env: Pendulum-v1\nimitation:\n  labels: 5\n  rounds: 10\n", ["imitation.labels (5)", "rounds"],
                 id="fewer-labels-than-rounds"),
    pytest.param("env: Pendulum-v1\nimitation:\n  labels: -5\n", ["{file}:3: imitation.labels", "out of range"],
                 id="negative-labels"),
    pytest.param("env: Pendulum-v1\nimitation:\n  noise: .nan\n", ["imitation.noise"], id="nan-noise"),
    pytest.param("env: Pendulum-v1\nimitation:\n  expert: lqr\n", ["controller lqr: none for Pendulum-v1"],
                 id="expert-the-env-lacks"),
    pytest.param("env: CartPole-v1\nimitation:\n  expert: mpc\n", ["continuous action"], id="mpc-on-discrete"),
    pytest.param("env: Pendulum-v1\nimitation:\n  methodd: bc\n", ["imitation.methodd: unknown key", "method"],
                 id="unknown-key"),
    pytest.param("env: Pendulum-v1\nimitation:\n  rounds: 2\n  rounds: 3\n",
                 ["{file}:4: imitation.rounds: given twice (also on line 3)"], id="duplicate-key"),
]


@pytest.mark.parametrize("yaml, expected", IMITATION_ERRORS)
def test_imitation_config_error(run, tmp_path, yaml, expected):
    bad = str(tmp_path / "bad.yaml")
    with open(bad, "w") as f:
        f.write(yaml)
    r = run(["imitate", bad])
    assert r.returncode != 0, f"ddsrl imitate of a bad config exits non-zero: {r.stderr!r}"
    for text in expected:
        assert text.format(file=bad) in r.stderr, f"the error names {text.format(file=bad)!r}: {r.stderr!r}"


def test_expert_policy_of_another_env(run, tmp_path):
    pendulum = str(tmp_path / "pendulum.yaml")
    with open(pendulum, "w") as f:
        f.write("env: Pendulum-v1\nimitation:\n  method: bc\n  expert: demo\n  labels: 20\n  rounds: 1\n"
                "  updates_per_round: 10\neval:\n  episodes: 1\n  expert: false\n")
    policy = str(tmp_path / "pendulum.bin")
    r = run(["imitate", pendulum, "--out", policy, "--json"])
    assert r.returncode == 0, r.stderr
    other = str(tmp_path / "other.yaml")
    with open(other, "w") as f:
        f.write(f"env: CartDoublePole-v0\nimitation:\n  expert: {policy}\n")
    r = run(["imitate", other])
    assert r.returncode != 0 and "a policy for 'Pendulum-v1', not CartDoublePole-v0" in r.stderr, r.stderr
    garbage = str(tmp_path / "garbage.bin")
    with open(garbage, "wb") as f:
        f.write(b"\x00" * 40)
    with open(other, "w") as f:
        f.write(f"env: CartDoublePole-v0\nimitation:\n  expert: {garbage}\n")
    r = run(["imitate", other])
    assert r.returncode != 0 and "imitation.expert" in r.stderr and garbage in r.stderr, r.stderr


# (arguments, what stderr says, exit status): options that contradict each other are a wrong
# command line (64, as the help's statuses say); what a controller cannot do for that
# environment is an error of the run (1).
@pytest.mark.parametrize("args, expected, code", [
    pytest.param(["--controller", "ilqr", "--env", "CartPole-v1"], "continuous action", 1, id="ilqr-discrete"),
    pytest.param(["--controller", "mpc", "--env", "MountainCarContinuous-v0"], "no planning cost", 1, id="mpc-no-cost"),
    pytest.param(["--controller", "mpc", "--env", "CartDoublePole-v0", "--set", "swing_up=perhaps"],
                 "swing_up=perhaps", 1, id="bad-swing-up-option"),
    pytest.param(["--controller", "mpc", "--env", "Pendulum-v1", "--horizon", "0"], "horizon", 64, id="zero-horizon"),
    pytest.param(["--controller", "ilqg", "--env", "Pendulum-v1"], "ilqg", 64, id="unknown-controller"),
    pytest.param(["--controller", "dp", "--env", "CartPole-v1"], "Pendulum-v1 has one", 1, id="dp-other-env"),
    pytest.param(["--controller", "dp", "--env", "Pendulum-v1", "--horizon", "5"], "--horizon: is for", 64,
                 id="dp-horizon"),
    pytest.param(["--controller", "lqr", "--env", "CartDoublePole-v0", "--horizon", "5"], "--horizon: is for", 64,
                 id="lqr-horizon"),
    pytest.param(["policy.bin", "--controller", "dp", "--env", "Pendulum-v1"], "not both", 64,
                 id="policy-and-controller"),
    pytest.param(["policy.bin", "--set", "g=5"], "--env/--set: go with --controller", 64, id="policy-and-set"),
    pytest.param(["--controller", "lqr"], "--controller: needs --env", 64, id="controller-without-env"),
    pytest.param([], "needs a policy file or --controller", 64, id="nothing-to-evaluate"),
])
def test_planning_controller_errors(run, args, expected, code):
    r = run(["eval"] + args)
    assert r.returncode == code and expected in r.stderr, f"ddsrl eval {' '.join(args)}: {r.returncode} {r.stderr!r}"


def test_planning_controllers_report_their_speed(run):
    r = run(["eval", "--controller", "mpc", "--env", "Pendulum-v1", "--episodes", "2", "--json"])
    assert r.returncode == 0, r.stderr
    j = last_json(r.stdout)
    assert j["controller"] == "mpc" and j["eval_episodes"] == 2 and j["ms_per_step_median"] > 0, j
    assert j["eval_mean"] > -400, f"MPC swings the pendulum up: {j}"
