"""Your own aircraft: from a linear pitch model and its actuator to a design, flown in closed loop.

The airframe is a short-period model with an elevator (illustrative light-aircraft numbers, in no
other file of the project), x = [α, q, θ], u = elevator from trim [rad], measured [θ, q]. The recipe
(docs/design-recipe.md) puts the actuator's lag in front, inverts the model, places the poles and
sizes the NN; sim.LinearPlant flies it with the actuator's delay, lag and limits and sensor noise.

Run: python examples/02_your_own_plant.py
"""
import math

import numpy as np
import scipy.signal

from aofc_rt import design, metrics, sim

DEG = math.pi / 180

# The airframe: α' = Zα α + q, q' = Mα α + Mq q + Mδ δ, θ' = q.
Z_alpha, M_alpha, M_q, M_delta = -1.2, -6.0, -1.8, -9.0
model = scipy.signal.StateSpace([[Z_alpha, 1.0, 0.0], [M_alpha, M_q, 0.0], [0.0, 1.0, 0.0]],
                                [[0.0], [M_delta], [0.0]],
                                [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [[0.0], [0.0]])
servo = design.Actuator(tau=0.05, delay=0.01, rate=60 * DEG, pos_min=-25 * DEG, pos_max=20 * DEG)

# The recipe: a design that follows 5° attitude steps within the servo's rate and travel, with its
# default law, and the linear design of the same structure (no adaptive element) beside it.
adaptive = design.for_plant(model, servo, rate_hz=100, amplitude=5 * DEG)
linear = design.for_plant(model, servo, rate_hz=100, amplitude=5 * DEG, adaptive=False)
print(f"bandwidth {adaptive.info['omega']:.3g} rad/s, relative degree {adaptive.r}, "
      f"d_r = {adaptive.info['inversion']['d_r']:.4g}, law {adaptive.adaptation!r}")


def command(t):
    return 5 * DEG * ((t >= 1.0) - (t >= 6.0) - (t >= 11.0) + (t >= 16.0))


noise = [0.05 * DEG, 0.2 * DEG]                   # θ and q sensors
for label, dsg in (("linear", linear), ("adaptive", adaptive)):
    for effectiveness in (1.0, 0.6):
        plant = sim.LinearPlant(model, servo, dsg.dt, effectiveness=effectiveness, noise=noise, seed=1)
        out = sim.run(dsg, plant=plant, duration=20.0, command=command)
        away = metrics.away_from_onsets(out)
        theta = np.array(plant.truth[:len(out["t"])])     # the airframe's θ, not the noisy sensor's
        rms = np.sqrt(np.mean((out["y_rm"] - theta)[away] ** 2))
        print(f"{label:8s} elevator x{effectiveness}: RMS(y_rm - theta) {rms / DEG:.3f} deg, "
              f"peak surface {np.max(np.abs(out['delta'])) / DEG:.2f} deg")
