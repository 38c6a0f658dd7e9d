"""Design and fly: the paper's R-50 helicopter pitch loop, with and without the neural network.

r50.paper_design() is the paper's design at 200 Hz as an aofc_rt.design.Design; it records its own
plant (r50.Plant, the linear helicopter with the actuator's lag, delay and limits) and the paper's
command (10° pitch steps up, back, down, back), so sim.run needs no more than the design. sim.run
steps the C++ Controller (aofc_rt.Controller) against the plant, one output row per 5 ms sample,
and aofc_rt.metrics measures the run.

Run: python examples/01_design_and_fly.py
"""
import math

from aofc_rt import Controller, metrics, r50, sim

DEG = math.pi / 180

# Two designs of one structure: the adaptive one (the NN on, the paper's) and the same loop without
# the adaptive element, to see what the NN adds on a plant the design's model gets wrong (the
# design's M̂δ, M̂q are 0.7 and 2 times the plant's: r50.paper_design's md_hat_ratio, mq_hat_ratio).
adaptive = r50.paper_design()
linear = r50.paper_design(adaptive=False)
print(f"design: {1 / adaptive.dt:g} Hz, relative degree {adaptive.r}, NN window {adaptive.n1}, "
      f"{adaptive.n2} hidden neurons, (r, n_c, n_ybar, n1, n2) = {adaptive.dims}")

# The C++ controller itself: one step from rest with a 1° command, the command it returns [rad]
# (negative: the R-50's pitch control derivative Mδ is negative, nose-up takes a negative δ).
c = Controller(adaptive)
u = c.step(1 * DEG, 0.0, [0.0])
print(f"one step of aofc_rt.Controller: y_com 1 deg from rest -> u_cmd {u / DEG:.4f} deg")

for label, design in (("linear", linear), ("adaptive", adaptive)):
    out = sim.run(design, backend="cpp", duration=13.0)   # the paper's 13 s run
    s = metrics.summary(out, design)       # y read as an angle, in degrees
    away = metrics.away_from_onsets(out)   # leave out the 0.5 s after each step
    rms_away = metrics.rms_tracking_error(out, "y_rm", mask=away) / DEG
    steps = metrics.step_responses(out)
    print(f"{label:8s}: RMS(y_rm - theta) {s['rms_e_hedged_deg']:.3f} deg ({rms_away:.3f} away from steps), "
          f"residual oscillation {s['max_residual_p2p_deg']:.3f} deg p2p, "
          f"actuator on a limit {100 * s['limit_fraction']:.1f} % of the run, "
          f"first step's rise {steps[0]['theta']['rise_s']:.3f} s, max |W| {s['max_abs_W']:.3f}")
