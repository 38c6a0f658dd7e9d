"""aofc_rt.campaign.spec: every documented key and refusal fed, the draws pinned to their documented
SeedSequence keys, distributions at their bounds, and the bounds of what a campaign can run."""
import math
import re
import tracemalloc

import numpy as np
import pytest
from conftest import bits

from aofc_rt import campaign, r50
from aofc_rt.campaign import engine
from aofc_rt.campaign import spec as cspec
from aofc_rt.studies.r50 import loop

SEED = 11
BASE = f'[campaign]\nseed = {SEED}\n[[designs]]\nname = "a"\n[[designs]]\nname = "b"\n'


def _spec(extra: str, head: str = BASE):
    return campaign.loads(head + extra, "t.toml")


def _rng(j: int, k: int):
    """The documented generator of sample j's parameter k (k = len(PARAMETERS): the noise)."""
    return np.random.default_rng(np.random.SeedSequence(SEED, spawn_key=(j, k)))


# ---- the documented keys of the draws --------------------------------------------------------

def test_parameters_in_their_documented_order():
    """The spawn key of a parameter is its position in this order: reordering it changes every case."""
    assert cspec.PARAMETERS == (
        *(f"plant.{c}" for c in r50.COEFFICIENTS), "plant.tau", "plant.T_D", "plant.pos_limit", "plant.rate_limit",
        "sensors.theta_bias", "sensors.q_bias", "sensors.theta_noise", "sensors.q_noise",
        "command.amplitude_deg", "command.t_on", "command.hold", "design.md_hat_ratio", "design.mq_hat_ratio")
    assert list(r50.COEFFICIENTS) == ["Xu", "Xq", "Xth", "Xb", "Xw", "Mu", "Mq", "Mb", "Mw", "Bu", "Bb", "Zu", "Zq",
                                      "Zth", "Zb", "Zw", "Xd", "Md", "Bd", "Zd"]      # eq. 69's order


def _range(name: str) -> tuple[float, float]:
    """A valid range of ``name`` that the draws can tell apart."""
    nom = cspec.NOMINAL[name]
    if name in ("command.t_on", "command.hold"):
        return 1.0, 2.0
    if nom == 0.0:
        return (0.0, 0.01) if name.endswith("noise") else (-0.01, 0.01)
    return sorted((0.8 * nom, 1.2 * nom))


@pytest.mark.parametrize("k", range(len(cspec.PARAMETERS)))
def test_each_parameters_draw_is_its_documented_seed_sequence(k):
    """Sample j's draw of parameter k is default_rng(SeedSequence(seed, spawn_key=(j, k))), the same
    for every design of the sample; the other parameters keep their nominal values."""
    name = cspec.PARAMETERS[k]
    lo, hi = _range(name)
    section, key = name.split(".", 1)
    s = _spec(f"[{section}.{key}]\ndist = \"uniform\"\nlow = {lo!r}\nhigh = {hi!r}\n")
    for j in range(4):
        want = _rng(j, k).uniform(lo, hi)
        for d, design in enumerate(("a", "b")):
            c = s.case(2 * j + d)
            assert (c["sample"], c["design"], c["seed"]) == (j, design, SEED)
            assert bits(c[name]) == bits(want), (name, j, d)
            assert all(c[p] == cspec.NOMINAL[p] for p in cspec.PARAMETERS if p != name)


def test_normal_and_choice_draws_are_their_documented_seed_sequence():
    s = _spec('[plant.Mq]\ndist = "normal"\nrel_std = 0.1\n[plant.Md]\ndist = "normal"\nmean = -30.0\nstd = 2.0\n'
              '[command.amplitude_deg]\ndist = "choice"\nvalues = [3.0, 6.0, 9.0]\n')
    k_mq, k_md, k_a = (cspec.PARAMETERS.index(n) for n in ("plant.Mq", "plant.Md", "command.amplitude_deg"))
    nom = cspec.NOMINAL["plant.Mq"]
    for j in range(5):
        c = s.case(2 * j + 1)
        assert bits(c["plant.Mq"]) == bits(nom + 0.1 * abs(nom) * _rng(j, k_mq).standard_normal())
        assert bits(c["plant.Md"]) == bits(-30.0 + 2.0 * _rng(j, k_md).standard_normal())
        assert c["command.amplitude_deg"] == (3.0, 6.0, 9.0)[int(_rng(j, k_a).integers(3))]


def test_noise_is_its_documented_seed_sequence():
    """Sample j's sensor noise is SeedSequence(seed, spawn_key=(j, len(PARAMETERS))), scaled by the
    case's standard deviations; both designs of a sample see the same noise and bias."""
    s = _spec('[sensors.theta_noise]\ndist = "fixed"\nvalue = 0.001\n[sensors.q_noise]\ndist = "fixed"\n'
              'value = 0.004\n[sensors.q_bias]\ndist = "fixed"\nvalue = 0.02\n')
    n = len(cspec.PARAMETERS)
    for j in range(3):
        z = _rng(j, n).standard_normal((2600, 2))
        assert np.array_equal(bits(s.noise_rng(j).standard_normal(4)), bits(_rng(j, n).standard_normal(4)))
        for d in (0, 1):
            b = engine.build(s, s.case(2 * j + d))
            assert np.array_equal(bits(b.noise), bits(z * np.array([0.001, 0.004])))
            assert np.array_equal(bits(b.bias), bits(np.array([0.0, 0.02])))
    assert engine.build(_spec(""), _spec("").case(0)).noise is None      # no sensor key: no noise


def test_every_campaign_and_design_key_is_read():
    s = campaign.loads('[campaign]\nname = "n"\nseed = 5\nduration = 4.5\nrate_hz = 100.0\nsubsteps = 4\n'
                       'cases_per_task = 9\nlimits_max = 0.25\n[[designs]]\nname = "x"\nbase = "tuned"\n'
                       'adaptive = false\nhedge = false\n', "k.toml")
    assert (s.name, s.seed, s.duration, s.rate_hz, s.substeps, s.cases_per_task, s.limits_max) == \
        ("n", 5, 4.5, 100.0, 4, 9, 0.25)
    assert s.designs == (cspec.Design("x", (("base", "tuned"), ("adaptive", False), ("hedge", False))),)
    assert set(cspec._CAMPAIGN_KEYS) == {"name", "seed", "duration", "rate_hz", "substeps", "cases_per_task",
                                         "limits_max"}
    c = s.case(0)
    assert (c["base"], c["adaptive"], c["hedge"]) == ("tuned", False, False)
    d = campaign.loads("", "d.toml")
    assert (d.name, d.seed, d.duration, d.rate_hz, d.substeps, d.cases_per_task, d.limits_max) == \
        ("d.toml", 0, 13.0, 200.0, 10, 50, 0.5)
    assert d.designs == (cspec.Design("paper", (("base", "paper"), ("adaptive", True), ("hedge", True))),)
    for base in cspec.BASES:
        assert campaign.loads(f'[[designs]]\nname = "x"\nbase = "{base}"\n').designs[0].base == base


# ---- distributions at their bounds -------------------------------------------------------------

@pytest.mark.parametrize("text", [
    '[plant.tau]\ndist = "uniform"\nlow = 5e-324\nhigh = 0.05\n',        # > 0: the smallest positive
    '[plant.tau]\ndist = "normal"\nrel_std = 0.1\nlow = 1e-9\n',
    '[plant.T_D]\ndist = "uniform"\nlow = 0.0\nhigh = 0.05\n',            # >= 0: 0 itself
    '[sensors.q_noise]\ndist = "normal"\nmean = 0.0\nstd = 0.0\n',
    '[command.hold]\ndist = "uniform"\nlow = 1.0\nhigh = 2.0\n',           # >= 1 s: 1 itself
    '[command.t_on]\ndist = "choice"\nvalues = [1.0, 1.5]\n',
    '[command.hold]\ndist = "fixed"\nvalue = 1.0\n',
    '[plant.Md]\ndist = "uniform"\nlow = -30.0\nhigh = -30.0\n',            # an empty range: one point
    '[plant.Md]\ndist = "normal"\nstd = 1.0\nlow = -30.0\nhigh = -30.0\n',
    '[plant.Md]\ndist = "uniform"\nrel = 0.0\n',
    '[campaign]\nlimits_max = 0.0\n', '[campaign]\nlimits_max = 1.0\n',
    '[campaign]\nsubsteps = 1\n', f'[campaign]\nsubsteps = {r50.MAX_SUBSTEPS}\n',
    '[campaign]\nseed = 0\n', f'[campaign]\nseed = {2 ** 63 - 1}\n',
    '[campaign]\ncases_per_task = 1\n', f'[campaign]\ncases_per_task = {cspec.MAX_CASES_PER_TASK}\n',
    f'[campaign]\nrate_hz = {cspec.RATE_HZ_MIN!r}\n', f'[campaign]\nrate_hz = {cspec.RATE_HZ_MAX!r}\n',
    f'[campaign]\nduration = {cspec.MAX_SAMPLES / 200.0!r}\n',            # MAX_SAMPLES samples exactly
    '[campaign]\nduration = 4.0\n',                                         # t_on + hold exactly
    '[campaign]\nduration = 4.5\n[command.hold]\ndist = "uniform"\nlow = 1.0\nhigh = 3.5\n',
])
def test_a_distribution_or_setting_at_its_bound_is_accepted(text):
    s = campaign.loads(text, "edge.toml")
    s.case(0)


@pytest.mark.parametrize("text, message", [
    ('[plant.tau]\ndist = "uniform"\nlow = 0.0\nhigh = 0.05\n', r"tau must stay > 0: .* reaches 0\.0"),
    ('[plant.tau]\ndist = "normal"\nrel_std = 0.1\nlow = 0.0\n', r"tau must stay > 0"),
    ('[plant.pos_limit]\ndist = "choice"\nvalues = [0.0, 0.1]\n', r"pos_limit must stay > 0"),
    ('[plant.rate_limit]\ndist = "fixed"\nvalue = -1.0\n', r"rate_limit must stay > 0"),
    ('[plant.T_D]\ndist = "uniform"\nlow = -1e-12\nhigh = 0.05\n', r"T_D must stay >= 0: .*-1e-12"),
    ('[sensors.theta_noise]\ndist = "normal"\nstd = 0.01\n', r"theta_noise must stay >= 0: .*-inf"),
    ('[sensors.q_noise]\ndist = "normal"\nmean = -1e-9\nstd = 0.0\n', r"q_noise must stay >= 0"),
    ('[command.hold]\ndist = "uniform"\nlow = 0.9999999\nhigh = 2.0\n', r"hold must stay >= 1 s"),
    ('[command.t_on]\ndist = "choice"\nvalues = [0.99, 2.0]\n', r"t_on must stay >= 1 s"),
    ('[campaign]\nlimits_max = -1e-9\n', r"limits_max: must be in \[0, 1\]"),
    ('[campaign]\nlimits_max = 1.0000001\n', r"limits_max: must be in \[0, 1\]"),
    ('[campaign]\nlimits_max = nan\n', r"limits_max: must be in \[0, 1\]"),
    ('[campaign]\nsubsteps = 0\n', r"substeps: must be in \[1, 1000\], got 0"),
    (f'[campaign]\nsubsteps = {r50.MAX_SUBSTEPS + 1}\n', r"substeps: must be in \[1, 1000\]"),
    ('[campaign]\nseed = -1\n', r"seed: must be in \[0, 2\*\*63\), got -1"),
    (f'[campaign]\nseed = {2 ** 63}\n', r"seed: must be in \[0, 2\*\*63\)"),
    ('[campaign]\ncases_per_task = 0\n', r"cases_per_task: must be in \[1, 100000\] \(memory per task\)"),
    ('[campaign]\ncases_per_task = -1\n', r"cases_per_task: must be in \[1, 100000\].*got -1"),
    (f'[campaign]\ncases_per_task = {cspec.MAX_CASES_PER_TASK + 1}\n', r"cases_per_task: must be in \[1, 100000\]"),
    ('[campaign]\nrate_hz = 0.01\n', r"rate_hz: must be in \[10, 1000\] Hz, got 0\.01"),
    ('[campaign]\nrate_hz = 9.999\n', r"rate_hz: must be in \[10, 1000\] Hz"),
    ('[campaign]\nrate_hz = 1000.001\n', r"rate_hz: must be in \[10, 1000\] Hz"),
    ('[campaign]\nrate_hz = 0.0\n', r"rate_hz: must be positive and finite"),
    ('[campaign]\nrate_hz = inf\n', r"rate_hz: must be positive and finite"),
    ('[campaign]\nduration = 1e6\n', r"duration: 1000000\.0 s at 200\.0 Hz is 200000000 samples per case, "
                                     r"more than 524288 \(memory per case"),
    (f'[campaign]\nduration = {(cspec.MAX_SAMPLES + 1) / 200.0!r}\n',
     r"duration: 2621\.445 s .* is 524289 samples per case, more than 524288"),
    ('[campaign]\nduration = nan\n', r"duration: must be positive and finite"),
    ('[campaign]\nduration = 3.999\n', r"duration: must cover t_on \+ hold"),
    ('[campaign]\nduration = 4.4\n[command.hold]\ndist = "uniform"\nlow = 1.0\nhigh = 3.5\n',
     r"duration: must cover t_on \+ hold .*1\.0 \+ 3\.5 s, got 4\.4"),
])
def test_a_distribution_or_setting_past_its_bound_is_refused(text, message):
    key = re.escape(re.match(r"\[([^\]]+)\]", text).group(1))
    with pytest.raises(campaign.SpecError, match=rf"^edge\.toml: \[{key}\] " + message):
        campaign.loads(text, "edge.toml")


def test_draws_reach_a_clip_bound_exactly_and_never_pass_it():
    """A normal clipped by low and high gives low and high themselves, and nothing outside."""
    s = _spec('[plant.Md]\ndist = "normal"\nstd = 50.0\nlow = -40.0\nhigh = -20.0\n')
    v = np.array([s.case(i)["plant.Md"] for i in range(0, 200, 2)])
    assert v.min() == -40.0 and v.max() == -20.0
    assert ((v == -40.0) | (v == -20.0) | ((v > -40.0) & (v < -20.0))).all()
    assert ((v > -40.0) & (v < -20.0)).any()
    point = _spec('[plant.Md]\ndist = "uniform"\nlow = -30.0\nhigh = -30.0\n')
    assert {point.case(i)["plant.Md"] for i in range(6)} == {-30.0}
    assert {_spec('[plant.Mq]\ndist = "uniform"\nrel = 0.0\n').case(i)["plant.Mq"] for i in range(4)} == \
        {cspec.NOMINAL["plant.Mq"]}


def test_rates_at_their_bounds_fly_every_base():
    """The bounds are real: at RATE_HZ_MIN and RATE_HZ_MAX, over the shortest run, every base design
    flies (a row with metrics, no exception); well above RATE_HZ_MAX the compiled loop refuses."""
    for rate in (cspec.RATE_HZ_MIN, cspec.RATE_HZ_MAX):
        designs = "".join(f'[[designs]]\nname = "{b}"\nbase = "{b}"\n' for b in cspec.BASES)
        s = campaign.loads(f"[campaign]\nrate_hz = {rate!r}\nduration = 2.0\nsubsteps = 2\n{designs}"
                           '[command.hold]\ndist = "fixed"\nvalue = 1.0\n', "rate.toml")
        rows = engine.run_cases(s, [s.case(i) for i in range(len(cspec.BASES))])
        assert [r["error"] for r in rows] == [""] * len(cspec.BASES), rate
        assert all(r["state"] in ("stable", "oscillating", "diverged") for r in rows)
        assert all(math.isfinite(r["projected_fraction"]) for r in rows)
    b = engine.build(s, s.case(0))
    b.design = r50.paper_design(rate_hz=3 * cspec.RATE_HZ_MAX)
    with pytest.raises(ValueError, match="compiled capacity"):
        loop.fly([b])


def test_a_flown_case_needs_at_most_BYTES_PER_SAMPLE_a_sample():
    """The memory bound per case holds for every base design (traced peak of one case's run)."""
    for base in cspec.BASES:
        s = campaign.loads(f'[[designs]]\nname = "x"\nbase = "{base}"\n[sensors.q_noise]\ndist = "fixed"\n'
                           'value = 0.001\n', "m.toml")
        engine.run_cases(s, [s.case(0)])                 # the design cached, as in a worker
        tracemalloc.start()
        try:
            engine.run_cases(s, [s.case(0)])
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak <= cspec.BYTES_PER_SAMPLE * cspec.samples(s.duration, s.rate_hz), base


def test_a_task_holds_one_batch_of_outputs_at_a_time():
    """run_cases flies batch_size cases at a time and keeps only their rows: a task's peak memory
    is one batch's, however many cases it has."""
    s = campaign.loads('[[designs]]\nname = "x"\n', "m.toml")
    n = cspec.samples(s.duration, s.rate_hz)
    size = engine.batch_size(s)
    assert size == engine.BATCH
    engine.run_cases(s, [s.case(0)])
    peaks = []
    for k in (size, 3 * size):
        tracemalloc.start()
        try:
            rows = engine.run_cases(s, (s.case(i) for i in range(k)))
            peaks.append(tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
        assert [r["case"] for r in rows] == list(range(k))
    assert peaks[1] <= size * cspec.BYTES_PER_SAMPLE * n
    assert peaks[1] < 1.25 * peaks[0]                   # three batches: the memory of one
    long = campaign.loads(f'[campaign]\nduration = {cspec.MAX_SAMPLES / 200.0!r}\n[[designs]]\nname = "x"\n')
    assert engine.batch_size(long) == 1
    mid = campaign.loads('[campaign]\nduration = 100.0\n[[designs]]\nname = "x"\n')
    assert engine.batch_size(mid) == engine.FLY_BYTES // (cspec.BYTES_PER_SAMPLE * 20000) < engine.BATCH


def test_batches_give_the_rows_of_one_case_at_a_time():
    """However the cases are batched, each row is the case's own (bits of every float)."""
    s = campaign.loads('[campaign]\nduration = 4.0\n[[designs]]\nname = "p"\n[[designs]]\nname = "t"\n'
                       'base = "tuned"\n[plant.Md]\ndist = "normal"\nrel_std = 0.2\n'
                       '[sensors.q_noise]\ndist = "fixed"\nvalue = 0.002\n', "b.toml")
    many = engine.run_cases(s, [s.case(i) for i in range(20)])
    for i in (0, 7, 19):
        one = engine.run_cases(s, [s.case(i)])[0]
        assert one.keys() == many[i].keys()
        for k, v in one.items():
            assert bits(v) == bits(many[i][k]) if isinstance(v, float) else v == many[i][k], k


# ---- every documented refusal ------------------------------------------------------------------

@pytest.mark.parametrize("text, message", [
    ("campaign = 3\n", r"\[campaign\] must be a table"),
    ("designs = []\n", r"\[designs\] must be one or more \[\[designs\]\] tables"),
    ("designs = 3\n", r"\[designs\] must be one or more"),
    ("designs = [3]\n", r"\[designs\.0\] must be a table"),
    ('[[designs]]\nname = "a"\ncolour = "red"\n', r"\[designs\.0\] colour: unknown key; known: name, base"),
    ('[[designs]]\nbase = "paper"\n', r"\[designs\.0\] name: missing"),
    ('[[designs]]\nname = "a"\n[[designs]]\nname = "a"\n', r"\[designs\] name: each design needs its own name"),
    ('[[designs]]\nname = "a"\nadaptive = 1\n', r"\[designs\.0\] adaptive: must be true or false, got 1"),
    ('[[designs]]\nname = "a"\nhedge = "yes"\n', r"\[designs\.0\] hedge: must be true or false"),
    ("[[designs]]\nname = 3\n", r"\[designs\.0\] name: must be a string, got 3"),
    ('[campaign]\nseed = 1.5\n', r"\[campaign\] seed: must be a whole number, got 1\.5"),
    ('[campaign]\nseed = true\n', r"\[campaign\] seed: must be a whole number, got True"),
    ('[campaign]\nduration = "long"\n', r"\[campaign\] duration: must be a number, got 'long'"),
    ('[campaign]\nrate_hz = false\n', r"\[campaign\] rate_hz: must be a number"),
    ('[campaign]\nname = 1\n', r"\[campaign\] name: must be a string"),
    ('[campaign]\nsubsteps = 2.0\n', r"\[campaign\] substeps: must be a whole number"),
    ("plant = 3\n", r"\[plant\] must be a table of parameters"),
    ("[plant]\nMd = 3\n", r"\[plant\.Md\] must be a table with dist"),
    ("[plant.Md]\nstd = 1\n", r"\[plant\.Md\] dist: missing; one of normal, uniform, fixed, choice"),
    ('[sensors.bias]\ndist = "fixed"\nvalue = 1\n', r"\[sensors\.bias\] unknown parameter; known in \[sensors\]: "
                                                    r"theta_bias, q_bias"),
    ('[plant.Md]\ndist = "choice"\n', r"\[plant\.Md\] values: missing, choice needs it"),
    ('[plant.Md]\ndist = "choice"\nvalues = []\n', r"\[plant\.Md\] values: must be a non-empty list of numbers"),
    ('[plant.Md]\ndist = "choice"\nvalues = 3.0\n', r"\[plant\.Md\] values: must be a non-empty list"),
    ('[plant.Md]\ndist = "choice"\nvalues = [1.0, "x"]\n', r"\[plant\.Md\] values: must be a finite number, got 'x'"),
    ('[plant.Md]\ndist = "choice"\nvalues = [1.0, nan]\n', r"\[plant\.Md\] values: must be a finite number, got nan"),
    ('[plant.Md]\ndist = "fixed"\nvalue = inf\n', r"\[plant\.Md\] value: must be a finite number, got inf"),
    ('[plant.Md]\ndist = "fixed"\nvalue = true\n', r"\[plant\.Md\] value: must be a finite number, got True"),
    ('[plant.Md]\ndist = "normal"\nmean = "a"\nstd = 1\n', r"\[plant\.Md\] mean: must be a finite number"),
    ('[plant.Md]\ndist = "uniform"\nlow = 1.0\nhigh = 2.0\nrel = 0.1\n', r"\[plant\.Md\] uniform: give low and high, "
                                                                         r"or rel"),
    ('[plant.Md]\ndist = "uniform"\n', r"\[plant\.Md\] uniform: give low and high, or rel"),
    ('[plant.Md]\ndist = "uniform"\nlow = 1.0\n', r"\[plant\.Md\] uniform: give both low and high"),
    ('[plant.Md]\ndist = "uniform"\nrel = -0.1\n', r"\[plant\.Md\] rel: must be >= 0, got -0\.1"),
    ('[plant.Md]\ndist = "normal"\nstd = 1.0\nrel_std = 0.1\n', r"\[plant\.Md\] std: give std or rel_std \(not both\)"),
    ('[plant.Md]\ndist = "normal"\nmean = 1.0\n', r"\[plant\.Md\] std: give std or rel_std"),
    ('[plant.Md]\ndist = "normal"\nrel_std = -0.1\n', r"\[plant\.Md\] rel_std: must be >= 0, got -0\.1"),
    ('[plant.Md]\ndist = "normal"\nstd = 1.0\nlow = 2.0\nhigh = 1.0\n', r"\[plant\.Md\] low: must be <= high, got 2\.0 "
                                                                        r"> 1\.0"),
    ('[plant.Md]\ndist = "fixed"\nvalue = 1.0\nlow = 0.0\n', r"\[plant\.Md\] low: not an argument of fixed; it takes "
                                                             r"value"),
    ('[plant.Md]\ndist = "uniform"\nrel = 0.1\nstd = 1.0\n', r"\[plant\.Md\] std: not an argument of uniform"),
])
def test_every_documented_refusal(text, message):
    with pytest.raises(campaign.SpecError, match=r"^bad\.toml: " + message):
        campaign.loads(text, "bad.toml")


def test_load_refuses_an_unreadable_or_binary_file(tmp_path):
    with pytest.raises(campaign.SpecError, match=r"nothere\.toml: cannot read: No such file"):
        campaign.load(tmp_path / "nothere.toml")
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\xff\xfe[campaign]\n")
    with pytest.raises(campaign.SpecError, match=r"^bin\.toml: not UTF-8 text$"):
        campaign.load(p)


def test_case_index_bounds():
    s = campaign.loads("", "c.toml")
    assert s.case(2 ** 53 - 1)["sample"] == 2 ** 53 - 1
    for i in (-1, 2 ** 53):
        with pytest.raises(ValueError, match=r"case: must be in \[0, 2\*\*53\)"):
            s.case(i)


# ---- cases that cannot be measured are rows, not a crash of the run ----------------------------

def test_a_command_without_a_step_is_an_infeasible_row():
    """An amplitude of 0 (or one that is 0 in rad) gives no step to measure: the case's row says so."""
    for amp in ("0.0", "-0.0", "5e-324"):
        s = campaign.loads(f'[[designs]]\nname = "a"\n[command.amplitude_deg]\ndist = "fixed"\nvalue = {amp}\n')
        r = engine.run_cases(s, [s.case(0)])[0]
        assert (r["state"], r["error"]) == ("infeasible", f"command.amplitude_deg: gives no step, got {float(amp)!r}")
    s = campaign.loads('[[designs]]\nname = "a"\n[command.amplitude_deg]\ndist = "normal"\nmean = 1.0\nstd = 5.0\n'
                       'low = 0.0\n', "clip.toml")
    rows = engine.run_cases(s, [s.case(i) for i in range(12)])
    zero = [r for r in rows if r["command.amplitude_deg"] == 0.0]
    assert zero and all(r["state"] == "infeasible" for r in zero)
    assert all(r["state"] != "infeasible" for r in rows if r["command.amplitude_deg"] != 0.0)


def test_a_run_ending_a_second_after_t_on_never_crashes():
    """At the shortest duration the spec accepts (t_on + hold, hold 1 s) the last hold may round to
    fewer samples than its second: such a case is an infeasible row with the reason, at any rate."""
    rng = np.random.default_rng(5)
    states = []
    for _ in range(30):
        rate, t_on = float(rng.uniform(cspec.RATE_HZ_MIN, cspec.RATE_HZ_MAX)), float(rng.uniform(1.0, 2.0))
        s = campaign.loads(f"[campaign]\nrate_hz = {rate!r}\nduration = {t_on + 1.0!r}\n[[designs]]\nname = \"a\"\n"
                           f'[command.t_on]\ndist = "fixed"\nvalue = {t_on!r}\n[command.hold]\ndist = "fixed"\n'
                           "value = 1.0\n", "short.toml")
        r = engine.run_cases(s, [s.case(0)])[0]
        states.append(r["state"])
        if r["state"] == "infeasible":
            assert r["error"].startswith("command: no hold after the first step lasts the 1 s")
        else:
            assert math.isfinite(r["max_residual_p2p_deg"])
    assert "infeasible" in states
