"""aofc_rt.plot.run: one figure of four panels of any sim.run output, each line holding its column's
values, the actuator's limits where the design puts them, the units of aofc_rt.spec in the labels,
and a figure (saying what is missing) for outputs without the optional columns."""
import sys

import numpy as np
import pytest
import scipy.signal

pytest.importorskip("matplotlib")

from matplotlib.figure import Figure  # noqa: E402

from aofc_rt import metrics, plot, r50, sim, spec  # noqa: E402
from aofc_rt.design import Actuator, for_plant  # noqa: E402

MODEL = scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]],
                                [[0.0], [-9.0], [0.0]], [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [[0.0], [0.0]])
SERVO = Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3)


def _lines(ax) -> dict:
    return {ln.get_label(): ln for ln in ax.get_lines()}


def _texts(ax) -> str:
    return " ".join(t.get_text() for t in ax.texts)


@pytest.fixture(scope="module")
def paper():
    d = r50.paper_design()
    return d, sim.run(d, duration=1.5, command=lambda t: 0.1 * (t >= 0.2))


@pytest.fixture(scope="module")
def mine():
    d = for_plant(MODEL, SERVO, 100)
    out = sim.run(d, plant=sim.LinearPlant(MODEL, SERVO, dt=d.dt), command=lambda t: 0.05 * (t >= 0.2), duration=1.5)
    return d, out


def test_four_panels_hold_the_columns_exactly(paper, tmp_path):
    d, out = paper
    fig = plot.run(out, d, title="R-50")
    assert isinstance(fig, Figure) and len(fig.axes) == 4
    a, b, c, w = fig.axes
    assert all(ax.get_shared_x_axes().joined(a, ax) for ax in fig.axes)   # one time axis
    la, lb, lc, lw = _lines(a), _lines(b), _lines(c), _lines(w)
    for ax_lines in (la, lb, lc, lw):
        for ln in ax_lines.values():
            if ln.get_label().startswith(("_", "position limits")):
                continue                                                    # the limit lines (below)
            assert np.array_equal(ln.get_xdata(), out["t"])
    assert np.array_equal(la["y"].get_ydata(), out["y"])
    assert np.array_equal(la["y_com"].get_ydata(), out["y_com"])
    assert np.array_equal(la["y_rm (hedged reference model)"].get_ydata(), out["y_rm"])
    assert np.array_equal(lb["delta (position)"].get_ydata(), out["delta"])
    assert np.array_equal(lb["delta_cmd (command)"].get_ydata(), out["delta_cmd"])
    assert np.array_equal(lc["v_ad (NN)"].get_ydata(), out["v_ad"])
    assert np.array_equal(lc["Δ (true inversion error)"].get_ydata(), out["Delta"])
    assert "Δ̂_h (estimate)" not in lc                                   # the paper's law estimates no Δ̂_h
    n = len(out["t"])
    assert np.array_equal(lw["‖W‖"].get_ydata(), np.linalg.norm(out["W"].reshape(n, -1), axis=1))
    assert np.array_equal(lw["‖V‖"].get_ydata(), np.linalg.norm(out["V"].reshape(n, -1), axis=1))
    assert lw["‖W‖"].get_ydata().max() > 0                                # the NN learned in this run
    assert fig.get_suptitle() == "R-50"
    fig.savefig(tmp_path / "r50.png")
    assert (tmp_path / "r50.png").stat().st_size > 10_000


def _hlines(ax) -> list[float]:
    """The levels of the horizontal lines (axhline: constant y, x in axes coordinates 0..1)."""
    return sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines()
                  if len(ln.get_ydata()) == 2 and ln.get_ydata()[0] == ln.get_ydata()[1]
                  and list(ln.get_xdata()) == [0, 1])


def test_limits_at_the_designs(paper, mine):
    d, out = paper
    pos, rate = metrics.actuator_limits(d)
    b = plot.run(out, d).axes[1]
    assert _hlines(b) == [-pos, pos] and pos == pytest.approx(np.radians(7.8), rel=1e-3)
    labels = [t.get_text() for t in b.get_legend().get_texts()]
    assert any(f"±{rate:.4g} rad/s" in s for s in labels), labels          # the rate limit noted
    d2, out2 = mine
    b2 = plot.run(out2, d2).axes[1]
    assert _hlines(b2) == [SERVO.pos_min, SERVO.pos_max]                   # the actuator's own travel
    assert plot.surface_limits(d2) == (-0.4, 0.3, 1.0)


def test_labels_carry_the_units(paper, mine):
    for d, out in (paper, mine):
        fig = plot.run(out, d)
        labels = [ax.get_ylabel() for ax in fig.axes]
        assert labels[0] == f"y [{spec.UNITS['y']}]"
        assert labels[1] == f"surface [{spec.UNITS['delta']}]"
        assert labels[2].endswith(f"[{spec.UNITS['v_ad']}]") and labels[2].startswith("v_ad")
        assert labels[3] == f"‖W‖ [{spec.UNITS['W']}], ‖V‖ [{spec.UNITS['V']}]"
        assert fig.axes[3].get_xlabel() == f"t [{spec.UNITS['t']}]"
    assert spec.UNITS["v_ad"] == "rad/s^2" and spec.UNITS["y"] == "rad"


def test_units_follow_the_designs_relative_degree(paper):
    d, out = paper

    class R2:                                                # the same design, read as r = 2
        r, params, info, dt = 2, d.params, d.info, d.dt

    assert plot.run(out, R2()).axes[2].get_ylabel() == "v_ad, Δ [rad/s]"

    class InMetres:                                          # info["units"], as the FMU reads it
        r, params, dt = 4, d.params, d.dt
        info = {**d.info, "units": {"y": "m", "u": "deg"}}

    fig = plot.run(out, InMetres())
    assert [ax.get_ylabel() for ax in fig.axes] == ["y [m]", "surface [deg]", "v_ad, Δ [m/s^3]",
                                                    "‖W‖ [m/s^3], ‖V‖ [1]"]


def test_estimate_without_the_true_delta(mine):
    d, out = mine
    assert "Delta" not in out and int(d.params["filter_order"]) > 0
    c = plot.run(out, d).axes[2]
    lc = _lines(c)
    assert np.array_equal(lc["Δ̂_h (estimate)"].get_ydata(), out["Delta_h_hat"])
    assert "Δ (true inversion error)" not in lc and c.get_ylabel() == "v_ad, Δ̂_h [rad/s^2]"
    assert np.abs(out["Delta_h_hat"]).max() > 0


def test_a_design_without_nn():
    d = for_plant(MODEL, SERVO, 100, adaptive=False)
    out = sim.run(d, plant=sim.LinearPlant(MODEL, SERVO, dt=d.dt), command=lambda t: 0.05, duration=0.3)
    fig = plot.run(out, d)
    assert len(fig.axes) == 4
    w = fig.axes[3]
    assert not w.get_lines() and "no NN" in _texts(w)
    assert np.array_equal(_lines(fig.axes[0])["y"].get_ydata(), out["y"])


def test_missing_columns(paper):
    d, out = paper
    bare = {"t": out["t"], "y": out["y"]}
    fig = plot.run(bare, d)
    assert len(fig.axes) == 4
    a, b, c, w = fig.axes
    assert list(_lines(a)) == ["y"]
    assert "no delta or delta_cmd" in _texts(b) and len(_hlines(b)) == 2    # the limits still drawn
    assert "no Δ" in _texts(c) and not [ln for ln in c.get_lines()]
    assert "no W, V" in _texts(w) and not w.get_lines()
    fewer = {k: v for k, v in out.items() if k not in ("delta", "Delta", "V")}
    fig = plot.run(fewer, d)
    assert list(_lines(fig.axes[3])) == ["‖W‖"] and "delta (position)" not in _lines(fig.axes[1])
    assert "no Δ" in _texts(fig.axes[2])                                  # paper law: no Δ̂_h either
    for key in ("t", "y"):
        with pytest.raises(KeyError, match="'t' and 'y'"):
            plot.run({k: v for k, v in out.items() if k != key}, d)


def test_into_a_given_figure(paper):
    d, out = paper
    fig = Figure()
    assert plot.run(out, d, fig=fig) is fig and len(fig.axes) == 4
    with pytest.raises(ValueError, match="fig: must be empty"):
        plot.run(out, d, fig=fig)


def test_no_matplotlib_names_the_extra(paper, monkeypatch):
    d, out = paper
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match=r"pip install aofc_rt\[plot\]"):
        plot.run(out, d)
