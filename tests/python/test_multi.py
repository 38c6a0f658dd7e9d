"""aofc_rt.MultiController: N channels together, each giving the bits it gives alone."""
import math
import pickle

import numpy as np
import pytest
import scipy.signal
from conftest import bits

import aofc_rt
from aofc_rt import MultiController, design, r50
from aofc_rt.reference import Controller as ReferenceController


@pytest.fixture(scope="module")
def designs():
    """Three channels of different shapes at 200 Hz: the paper's R-50 pitch, a short-period model's
    recipe design (observer law, with an integrator), and a rate loop measuring nothing but y."""
    sp = scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]], [[0.0], [-9.0], [0.0]],
                                 [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [[0.0], [0.0]])
    servo = design.Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3)
    rate_loop = scipy.signal.StateSpace([[-2.0]], [[8.0]], [[1.0]], [[0.0]])
    motor = design.Actuator(tau=0.05, rate=2.0, pos_min=-0.5, pos_max=0.5)
    return (r50.paper_design(), design.for_plant(sp, servo, 200.0),
            design.for_plant(rate_loop, motor, 200.0, integral=False, n1=4, n2=2, a_sigma=(1.0, 0.5)))


def _inputs(designs, n, seed=3):
    """y_com steps and measured signals that move every channel's NN."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * designs[0].dt
    y_com = np.stack([0.1 * (t > 0.2), -0.05 * (t > 0.5), 0.2 * np.sin(3 * t)], axis=1)
    y = 0.8 * y_com + 0.01 * rng.standard_normal((n, 3))
    ybar = [0.05 * rng.standard_normal((n, d.n_ybar)) for d in designs]
    return y_com, y, ybar


def _alone(designs, y_com, y, ybar, cls=aofc_rt.Controller, hook=None):
    """Each channel flown by its own controller: u (n, N), status (n, N)."""
    n = len(y_com)
    u, st = np.empty((n, len(designs))), np.empty((n, len(designs)), dtype=np.uint32)
    for i, d in enumerate(designs):
        c = cls(d)
        for k in range(n):
            if hook:
                hook(k, i, c)
            u[k, i] = c.step(y_com[k, i], y[k, i], ybar[i][k])
            st[k, i] = c.telemetry()["status"]
    return u, st


def _together(mc, y_com, y, ybar, hook=None):
    n = len(y_com)
    u, st = np.empty((n, mc.n)), np.empty((n, mc.n), dtype=np.uint32)
    for k in range(n):
        if hook:
            hook(k, mc)
        u[k] = mc.step(y_com[k], y[k], [b[k] for b in ybar])
        st[k] = mc.status()
    return u, st


def test_each_channel_gives_its_bits_alone(designs):
    y_com, y, ybar = _inputs(designs, 1500)
    u, st = _together(MultiController(designs), y_com, y, ybar)
    ua, sa = _alone(designs, y_com, y, ybar)
    assert np.array_equal(bits(u), bits(ua)) and np.array_equal(st, sa)
    assert np.all(np.abs(u).max(axis=0) > 0), "every channel commands something"


def test_the_reference_twin_gives_the_same_bits(designs):
    y_com, y, ybar = _inputs(designs, 300)
    u, st = _together(MultiController(designs), y_com, y, ybar)
    ur, sr = _together(MultiController(designs, backend="reference"), y_com, y, ybar)
    ua, sa = _alone(designs, y_com, y, ybar, cls=ReferenceController)
    assert np.array_equal(bits(u), bits(ur)) and np.array_equal(bits(ur), bits(ua))
    assert np.array_equal(st, sr) and np.array_equal(sr, sa)


def test_a_bad_sample_is_held_in_its_channel_alone(designs):
    y_com, y, ybar = _inputs(designs, 600)
    y_bad = y.copy()
    y_bad[200:203, 1] = np.nan
    u, st = _together(MultiController(designs), y_com, y_bad, ybar)
    clean, _ = _alone(designs, y_com, y, ybar)
    alone_bad, sa = _alone(designs, y_com, y_bad, ybar)
    assert np.array_equal(bits(u[:, [0, 2]]), bits(clean[:, [0, 2]]))
    assert np.array_equal(bits(u[:, 1]), bits(alone_bad[:, 1])) and np.array_equal(st, sa)
    assert np.all(st[200:203, 1] & aofc_rt.Status.REJECTED) and not np.any(st[200:203, [0, 2]])
    assert not np.array_equal(bits(u[203:, 1]), bits(clean[203:, 1]))      # the hold shows in channel 1 only


def test_engage_per_channel(designs):
    y_com, y, ybar = _inputs(designs, 500)

    def off(k, mc):
        if k == 100:
            mc.engage(False, channel=0)

    def off_alone(k, i, c):
        if k == 100 and i == 0:
            c.engage(False)
    u, _ = _together(MultiController(designs), y_com, y, ybar, hook=off)
    ua, _ = _alone(designs, y_com, y, ybar, hook=off_alone)
    clean, _ = _alone(designs, y_com, y, ybar)
    assert np.array_equal(bits(u), bits(ua))
    assert not np.array_equal(bits(u[:, 0]), bits(clean[:, 0])) and np.array_equal(bits(u[:, 1:]), bits(clean[:, 1:]))
    with pytest.raises(ValueError, match=r"channel: must be an index in \[0, 3\), got 3"):
        MultiController(designs).engage(True, channel=3)


@pytest.mark.parametrize("backend", ["cpp", "reference"])
def test_checkpoints_and_pickles_cover_every_channel(designs, backend):
    y_com, y, ybar = _inputs(designs, 240)
    mc = MultiController(designs, backend=backend)
    _together(mc, y_com[:120], y[:120], [b[:120] for b in ybar])
    saved, copy = mc.state(), pickle.loads(pickle.dumps(mc))
    rest = (y_com[120:], y[120:], [b[120:] for b in ybar])
    want, _ = _together(mc, *rest)
    fresh = MultiController(designs, backend=backend)
    fresh.set_state(saved)
    assert np.array_equal(bits(_together(fresh, *rest)[0]), bits(want))
    assert np.array_equal(bits(_together(copy, *rest)[0]), bits(want))
    assert len(saved) == 3 and all(np.any(s["E_hat"] != 0) for s in saved)          # every channel has moved


def test_a_malformed_checkpoint_names_its_channel_and_changes_nothing(designs):
    y_com, y, ybar = _inputs(designs, 50)
    mc = MultiController(designs)
    _together(mc, y_com, y, ybar)
    before = mc.state()
    bad = [dict(s) for s in before]
    bad[0] = mc.channels[0].state()
    bad[0]["x_rm"] = np.zeros(7)
    bad[2] = dict(bad[2], W=np.full_like(bad[2]["W"], np.nan))
    with pytest.raises(ValueError, match=r"^states\[0\]: "):
        mc.set_state(bad)
    bad[0] = before[0]
    with pytest.raises(ValueError, match=r"^states\[2\]: "):
        mc.set_state(bad)
    after = mc.state()
    assert all(np.array_equal(bits(a[k]), bits(b[k])) for a, b in zip(before, after) for k in a)


def test_step_many_is_step_over_the_stream(designs):
    y_com, y, ybar = _inputs(designs, 400)
    u, st = MultiController(designs).step_many(y_com, y, ybar)
    u1, s1 = _together(MultiController(designs), y_com, y, ybar)
    assert u.shape == (400, 3) and np.array_equal(bits(u), bits(u1)) and np.array_equal(st, s1)


def test_bad_input_names_the_channel_and_the_field(designs):
    mc = MultiController(designs)
    with pytest.raises(ValueError, match=r"designs\[1\]\.dt: is 0\.01, designs\[0\]'s is 0\.005"):
        MultiController([designs[0], r50.paper_design(rate_hz=100.0)])
    with pytest.raises(ValueError, match=r"y: must have one value per channel \(3\), got 2 values"):
        mc.step([0.0] * 3, [0.0] * 2, [[0.0], [0.0], []])
    with pytest.raises(ValueError, match=r"ybar\[2\]: has 1 values, channel 2 measures n_ybar = 0"):
        mc.step([0.0] * 3, [0.0] * 3, [[0.0], [0.0], [0.0]])
    with pytest.raises(ValueError, match=r"ybar\[0\]: must have shape \(4, 1\), got \(4, 2\)"):
        mc.step_many(np.zeros((4, 3)), np.zeros((4, 3)), [np.zeros((4, 2)), np.zeros((4, 1)), None])
    with pytest.raises(TypeError, match=r"designs\[1\]: must be an aofc_rt.design.Design"):
        MultiController([designs[0], "pitch"])
    assert mc.status() == (0, 0, 0) and all(math.isfinite(t["v_ad"]) for t in mc.telemetry())


# ---- sim.run with several designs ---------------------------------------------------------------

def _plants(designs, seed=5):
    """A LinearPlant per channel, each its design's own model and actuator (the R-50's a twin of its airframe)."""
    from aofc_rt import sim
    out = []
    for i, d in enumerate(designs):
        if "model" in d.info:
            out.append(sim.LinearPlant(d.info["model"], d.info["actuator"], d.dt, noise=1e-3, seed=seed + i))
        else:
            out.append(r50.Plant(dt=d.dt))
    return out


def test_sim_run_of_several_designs_flies_each_channel_as_alone(designs):
    from aofc_rt import sim

    def command(t):
        return [0.1 * (t >= 0.2), -0.05 * (t >= 0.4), 0.1 * (t >= 0.1)]
    out = sim.run(list(designs), plant=sim.Channels(_plants(designs)), command=command, duration=1.5)
    n = round(1.5 / designs[0].dt)
    assert out["y"].shape == (n, 3) and out["v_ad"].shape == (n, 3) and out["delta"].shape == (n, 3)
    assert [w.shape for w in out["W"]] == [(n, d.n2 + 1) for d in designs]
    for i, (d, p) in enumerate(zip(designs, _plants(designs))):
        alone = sim.run(d, plant=p, command=lambda t, i=i: command(t)[i], duration=1.5)
        for key in ("y", "y_com", "y_rm", "y_rm_unhedged", "delta_cmd", "v_ad", "status", "delta", "e"):
            assert np.array_equal(bits(out[key][:, i]), bits(alone[key])), (i, key)
        for key in ("ybar", "W", "V"):
            assert np.array_equal(bits(out[key][i]), bits(alone[key])), (i, key)
    assert np.max(np.abs(out["y"]), axis=0).min() > 0.01            # every channel flew its steps


def test_sim_run_of_several_designs_refuses_a_wrong_count(designs):
    from aofc_rt import sim
    plant = sim.Channels(_plants(designs))
    with pytest.raises(ValueError, match=r"command\(t\): must have one value per channel \(3\), got 2 values"):
        sim.run(list(designs), plant=plant, command=lambda t: [0.0, 0.0], duration=0.1)
    with pytest.raises(ValueError, match="command and plant: required"):
        sim.run(list(designs), duration=0.1)
    with pytest.raises(ValueError, match=r"plants\[1\]\.dt: is 0\.01, plants\[0\]'s is 0\.005"):
        sim.Channels([r50.Plant(dt=0.005), r50.Plant(dt=0.01)])


def test_sensors_on_several_channels_draw_once_per_sample_channel_after_channel(designs):
    from aofc_rt import sim
    noise = [(0.01, 0.02), 0.0, 0.005]
    bias = [0.001, 0.0, (0.002,)]
    noisy = sim.Sensors(sim.Channels(_plants(designs)), noise, bias, seed=7)
    out = sim.run(list(designs), plant=noisy, command=lambda t: [0.1, -0.05, 0.1 * (t >= 0.1)], duration=0.5)
    n = len(out["t"])
    # Each sample's draw covers every measurement: y_0, q_0, y_1, its ȳ, y_2 (no ȳ).
    counts = [1 + d.n_ybar for d in designs]
    w = np.random.default_rng(7).standard_normal((n, sum(counts)))
    truth = np.array(noisy.truth[:n])
    assert np.array_equal(bits(out["y"][:, 0]), bits(truth[:, 0] + 0.001 + 0.01 * w[:, 0]))
    assert np.array_equal(bits(out["y"][:, 2]), bits(truth[:, 2] + 0.002 + 0.005 * w[:, sum(counts[:2])]))
    # A channel without noise or bias measures its plant's own output.
    assert np.array_equal(bits(out["y"][:, 1]), bits(truth[:, 1]))
    assert not np.array_equal(out["y"][:, 0], truth[:, 0])


def test_sensors_on_several_channels_refuse_a_wrong_layout(designs):
    from aofc_rt import sim
    with pytest.raises(ValueError, match=r"noise: must be one number, or one entry per channel \(3\)"):
        sim.Sensors(sim.Channels(_plants(designs)), [0.1, 0.1])
    with pytest.raises(ValueError, match=r"bias\[2\]: must be finite, one per output"):
        sim.Sensors(sim.Channels(_plants(designs)), 0.0, [0.0, 0.0, (0.1, 0.2)])
    with pytest.raises(ValueError, match=r"noise\[0\]: must be >= 0"):
        sim.Sensors(sim.Channels(_plants(designs)), [-1.0, 0.0, 0.0])
