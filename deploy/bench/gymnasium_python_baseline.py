#!/usr/bin/env python3
"""Upper bound on Gymnasium's own Python step rate, for `ddsrl env bench` to be compared with.

Gymnasium is not installable here (no PyPI), so this times a faithful numpy transcription of
the step() of each classic-control environment (the same operations on numpy float64 scalars
and arrays, plus the time-limit counter and auto-reset), without Gymnasium's wrapper stack
(OrderEnforcing, PassiveEnvChecker, TimeLimit as separate objects). Real Gymnasium does strictly
more work per step, so these rates are upper bounds on its speed: ddsrl's speed-up over
Gymnasium is at least the ratio to these.

Needs numpy (Debian: python3-numpy, then run with /usr/bin/python3).
Usage: gymnasium_python_baseline.py [--seconds S] [--json]
"""
import json
import math
import sys
import time

try:
    import numpy as np
except ImportError:
    sys.exit("numpy is needed: apt-get install python3-numpy, then run with /usr/bin/python3")

rng = np.random.default_rng(0)


class CartPole:
    def __init__(self):
        self.state = rng.uniform(-0.05, 0.05, size=(4,)); self.t = 0

    def step(self, action):
        x, x_dot, theta, theta_dot = self.state
        force = 10.0 if action == 1 else -10.0
        costheta, sintheta = np.cos(theta), np.sin(theta)
        temp = (force + 0.05 * np.square(theta_dot) * sintheta) / 1.1
        thetaacc = (9.8 * sintheta - costheta * temp) / (0.5 * (4.0 / 3.0 - 0.1 * np.square(costheta) / 1.1))
        xacc = temp - 0.05 * thetaacc * costheta / 1.1
        x, x_dot = x + 0.02 * x_dot, x_dot + 0.02 * xacc
        theta, theta_dot = theta + 0.02 * theta_dot, theta_dot + 0.02 * thetaacc
        self.state = np.array((x, x_dot, theta, theta_dot), dtype=np.float64)
        terminated = bool(x < -2.4 or x > 2.4 or theta < -0.2095 or theta > 0.2095)
        self.t += 1
        return np.array(self.state, dtype=np.float32), 1.0, terminated, self.t >= 500


class Pendulum:
    def __init__(self):
        self.state = rng.uniform(low=[-np.pi, -1.0], high=[np.pi, 1.0]); self.t = 0

    def step(self, u):
        th, thdot = self.state
        u = np.clip(u, -2.0, 2.0)[0]
        costs = (((th + np.pi) % (2 * np.pi)) - np.pi) ** 2 + 0.1 * thdot**2 + 0.001 * (u**2)
        newthdot = np.clip(thdot + (3 * 10.0 / 2 * np.sin(th) + 3.0 * u) * 0.05, -8, 8)
        self.state = np.array([th + newthdot * 0.05, newthdot])
        self.t += 1
        obs = np.array([np.cos(self.state[0]), np.sin(self.state[0]), newthdot], dtype=np.float32)
        return obs, -costs, False, self.t >= 200


class Acrobot:
    def __init__(self):
        self.state = rng.uniform(-0.1, 0.1, size=(4,)); self.t = 0

    @staticmethod
    def dsdt(s):
        a = s[-1]; t1, t2, dt1, dt2 = s[:-1]
        d1 = 0.25 + (1.0 + 0.25 + 1.0 * np.cos(t2)) + 2.0
        d2 = (0.25 + 0.5 * np.cos(t2)) + 1.0
        phi2 = 0.5 * 9.8 * np.cos(t1 + t2 - np.pi / 2.0)
        phi1 = -0.5 * dt2**2 * np.sin(t2) - 2 * 0.5 * dt2 * dt1 * np.sin(t2) + 1.5 * 9.8 * np.cos(t1 - np.pi / 2) + phi2
        ddt2 = (a + d2 / d1 * phi1 - 0.5 * dt1**2 * np.sin(t2) - phi2) / (0.25 + 1.0 - d2**2 / d1)
        return dt1, dt2, -(d2 * ddt2 + phi1) / d1, ddt2, 0.0

    def step(self, a):
        y0 = np.append(self.state, [-1.0, 0.0, 1.0][a]); dt = 0.2
        k1 = np.asarray(self.dsdt(y0)); k2 = np.asarray(self.dsdt(y0 + dt / 2 * k1))
        k3 = np.asarray(self.dsdt(y0 + dt / 2 * k2)); k4 = np.asarray(self.dsdt(y0 + dt * k3))
        ns = (y0 + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))[:4]
        for i in (0, 1):
            while ns[i] > np.pi: ns[i] -= 2 * np.pi
            while ns[i] < -np.pi: ns[i] += 2 * np.pi
        ns[2] = min(max(ns[2], -4 * np.pi), 4 * np.pi); ns[3] = min(max(ns[3], -9 * np.pi), 9 * np.pi)
        self.state = ns; self.t += 1
        terminated = bool(-np.cos(ns[0]) - np.cos(ns[1] + ns[0]) > 1.0)
        s = self.state
        obs = np.array([np.cos(s[0]), np.sin(s[0]), np.cos(s[1]), np.sin(s[1]), s[2], s[3]], dtype=np.float32)
        return obs, -1.0 if not terminated else 0.0, terminated, self.t >= 500


class MountainCar:
    def __init__(self):
        self.state = np.array([rng.uniform(-0.6, -0.4), 0]); self.t = 0

    def step(self, action):
        position, velocity = self.state
        velocity += (action - 1) * 0.001 + math.cos(3 * position) * (-0.0025)
        velocity = np.clip(velocity, -0.07, 0.07)
        position = np.clip(position + velocity, -1.2, 0.6)
        if position == -1.2 and velocity < 0: velocity = 0
        terminated = bool(position >= 0.5 and velocity >= 0)
        self.state = (position, velocity); self.t += 1
        return np.array(self.state, dtype=np.float32), -1.0, terminated, self.t >= 200


class MountainCarContinuous:
    def __init__(self):
        self.state = np.array([rng.uniform(-0.6, -0.4), 0]); self.t = 0

    def step(self, action):
        position, velocity = self.state[0], self.state[1]
        force = min(max(action[0], -1.0), 1.0)
        velocity += force * 0.0015 - 0.0025 * math.cos(3 * position)
        velocity = min(max(velocity, -0.07), 0.07)
        position = min(max(position + velocity, -1.2), 0.6)
        if position == -1.2 and velocity < 0: velocity = 0
        terminated = bool(position >= 0.45 and velocity >= 0)
        reward = (100.0 if terminated else 0.0) - math.pow(action[0], 2) * 0.1
        self.state = np.array([position, velocity], dtype=np.float32); self.t += 1
        return self.state, reward, terminated, self.t >= 999


def bench(make, actions, seconds):
    env, steps, i = make(), 0, 0
    start = time.perf_counter()
    while True:
        for _ in range(1000):
            _, _, terminated, truncated = env.step(actions[i % len(actions)])
            i += 1
            if terminated or truncated:
                env = make()
        steps += 1000
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return steps / elapsed


def main(argv):
    seconds = float(argv[argv.index("--seconds") + 1]) if "--seconds" in argv else 2.0
    discrete = lambda n: [int(a) for a in rng.integers(0, n, size=4096)]
    box = lambda lo, hi: [np.array([a], dtype=np.float32) for a in rng.uniform(lo, hi, size=4096)]
    cases = [("CartPole-v1", CartPole, discrete(2)), ("Pendulum-v1", Pendulum, box(-2, 2)),
             ("Acrobot-v1", Acrobot, discrete(3)), ("MountainCar-v0", MountainCar, discrete(3)),
             ("MountainCarContinuous-v0", MountainCarContinuous, box(-1, 1))]
    rates = {}
    for name, make, actions in cases:
        rates[name] = bench(make, actions, seconds)
        if "--json" not in argv:
            print(f"{name:26s} {rates[name]:12.0f} steps/s (numpy transcription, upper bound on Gymnasium)")
    if "--json" in argv:
        print(json.dumps({"steps_per_second": rates}))


if __name__ == "__main__":
    main(sys.argv)
