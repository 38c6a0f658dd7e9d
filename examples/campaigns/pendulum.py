"""A scenario of your own: a campaign on a plant that is neither the R-50, a linear model nor JSBSim.

The plant is a pendulum driven by a torque motor, θ'' = −(g/l) sin θ − c θ' + k δ, flown by the
recipe's design for its linearisation about θ = 0. The spec names it ``scenario =
"pendulum:Pendulum"``; the module must import on the client and on every worker, e.g. with
``PYTHONPATH=examples/campaigns``::

    PYTHONPATH=examples/campaigns python -m aofc_rt.campaign run examples/campaigns/pendulum.toml \\
        --cases 200 --out out/pendulum

A scenario is any object with the members of ``aofc_rt.campaign.scenario.Scenario``: the parameters
it disperses, its design keys and the spec tables it reads, ``configure``, ``build(case)`` and
``score(out)``.
"""
import functools
import math

import numpy as np
import scipy.signal

from aofc_rt import design, metrics
from aofc_rt.campaign.scenario import Flight, Parameter

G = 9.81


class PendulumPlant:
    """The pendulum as an ``aofc_rt.sim.Plant``: y = θ, ȳ = [θ'], a first-order motor, RK4 sub-steps."""

    output_names = ("theta", "theta_dot")

    def __init__(self, dt, length, damping, gain, tau, noise, seed):
        self.dt, self.length, self.damping, self.gain, self.tau = dt, length, damping, gain, tau
        self.x = np.zeros(3)                       # θ, θ', motor δ
        self.noise = np.asarray(noise, dtype=float)
        self.rng = np.random.default_rng(seed)
        self.truth = []                            # the true θ of each measurement: tracking is judged on it
        self._m = self._measure()

    def _f(self, x, u):
        th, w, d = x
        return np.array([w, -G / self.length * math.sin(th) - self.damping * w + self.gain * d, (u - d) / self.tau])

    def _measure(self):
        self.truth.append(float(self.x[0]))
        m = self.x[:2] + self.noise * self.rng.standard_normal(2)
        return float(m[0]), [float(m[1])]

    @property
    def y(self):
        return self._m

    @property
    def delta(self):
        return float(self.x[2])

    def step(self, u):
        h = self.dt / 4
        for _ in range(4):
            k1 = self._f(self.x, u)
            k2 = self._f(self.x + h / 2 * k1, u)
            k3 = self._f(self.x + h / 2 * k2, u)
            k4 = self._f(self.x + h * k3, u)
            self.x = self.x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self._m = self._measure()
        return self._m


@functools.lru_cache(maxsize=8)
def _design(length, damping, gain, tau, rate_hz, adaptive):
    model = scipy.signal.StateSpace([[0.0, 1.0], [-G / length, -damping]], [[0.0], [gain]], np.eye(2),
                                    np.zeros((2, 1)))
    return design.for_plant(model, design.Actuator(tau=tau, rate=2.0, pos_min=-1.0, pos_max=1.0), rate_hz,
                            adaptive=adaptive, amplitude=0.3)


class Pendulum:
    parameters = {"plant.length": Parameter(1.0, "m", low=0.0, strict=True),
                  "plant.damping": Parameter(0.2, "1/s", low=0.0),
                  "plant.gain": Parameter(8.0, "rad/s^2", low=0.0, strict=True),
                  "sensors.theta_noise": Parameter(0.0, "rad", low=0.0),
                  "command.amplitude": Parameter(0.3, "rad")}
    design_keys = {"adaptive": True}
    tables = ()
    metrics = ("rms_e_away", "max_abs_e")
    worst = "max_abs_e"
    defaults = {"duration": 8.0, "rate_hz": 100.0}

    def __init__(self, settings=None):
        self.settings = settings or {}

    def configure(self, tables, settings):
        return Pendulum(dict(settings))

    def build(self, case):
        rate_hz = self.settings["rate_hz"]
        dsg = _design(1.0, 0.2, 8.0, 0.05, rate_hz, case["adaptive"])      # designed for the nominal pendulum
        seed = np.random.SeedSequence(case["seed"], spawn_key=(case["sample"], len(self.parameters)))
        plant = PendulumPlant(dsg.dt, case["plant.length"], case["plant.damping"], case["plant.gain"], 0.05,
                              [case["sensors.theta_noise"], 4 * case["sensors.theta_noise"]], seed)
        amp = case["command.amplitude"]
        return Flight(dsg, plant, lambda t: amp if 1.0 <= t < 5.0 else 0.0, self.settings["duration"])

    def score(self, out):
        e = out["y_rm"] - out["y_true"]
        if not np.all(np.isfinite(e)):
            return {"state": "diverged"}
        away = metrics.away_from_onsets(out)
        return {"state": "stable", "rms_e_away": float(np.sqrt(np.mean(e[away] ** 2))),
                "max_abs_e": float(np.max(np.abs(e)))}
