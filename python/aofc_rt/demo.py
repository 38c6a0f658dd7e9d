"""``python -m aofc_rt.demo`` (``make demo``): the paper's R-50 scenario without and with the NN, a short summary."""
from __future__ import annotations

import argparse
import time

from . import metrics, sim
from .r50 import paper_design


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--rate-hz", type=float, default=200.0)
    ap.add_argument("--duration", type=float, default=13.0)
    ap.add_argument("--backend", choices=("cpp", "reference"), default="cpp")
    args = ap.parse_args(argv)
    print(f"R-50 pitch, {args.rate_hz:g} Hz, {args.duration:g} s, steps of ±10 deg, backend {args.backend}")
    print(f"{'case':<10}{'rms e hedged':>14}{'rms e unhedged':>16}{'max p2p hold':>14}{'on limits':>11}"
          f"{'max|W|':>9}{'run s':>7}")
    for name, adaptive in (("no NN", False), ("with NN", True)):
        design = paper_design(rate_hz=args.rate_hz, adaptive=adaptive)
        t0 = time.perf_counter()
        out = sim.run(design, backend=args.backend, duration=args.duration)
        s = metrics.summary(out, design)
        print(f"{name:<10}{s['rms_e_hedged_deg']:>12.2f}°{s['rms_e_unhedged_deg']:>14.2f}°"
              f"{s['max_residual_p2p_deg']:>12.2f}°{100 * s['limit_fraction']:>10.0f}%{s['max_abs_W']:>9.3f}"
              f"{time.perf_counter() - t0:>7.2f}")
    print("p2p: peak-to-peak pitch over the last second of each command hold; on limits: actuator at its"
          " position or rate limit")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
