"""The footprint tables of docs/deploy.md, from the cross build (cross/cross.mk).

  footprint.py BUILD_DIR [--update [FILE ...]]   (FILE: a page under docs/; default docs/deploy.md)

Reads, for each firmware image set BUILD_DIR/fw_<cpu>_<scalar>: the section sizes of fp0.elf
(the startup and a loop, no controller), fp1.elf (+ NAME_init and NAME_step) and fp2.elf (+ every
function of the C API and one checkpoint buffer); fw.log (what the firmware measured under qemu:
sizeof, the painted stack, SysTick ticks under -icount shift=0 and their calibration); the
call graph with stack sizes that -fcallgraph-info=su wrote (NAME.ci, the static worst case).
Also fw_<cpu>_<scalar>/assert/fp1.elf and fp2.elf: the same images with the generated NAME.o built
without -DNDEBUG; their sections must equal fp1's and fp2's (exit status 1 if not: the generated
code's footprint would depend on the user's NDEBUG).
fw.log also holds each stress stream's steps, ticks, largest single step and painted stack
(cross/traces.py STREAMS): the worst case bounds the step. Exit status 1 also when a goal of the
tables is not met (unmet): flash, RAM, stack, the mean and the worst-case bound of instructions.
The C API of three R-50-sized channels (cross/cross.mk, channels): BUILD_DIR/fw_m7_double/multi's
fpm0.elf (no controller), fpm1.elf (+ NAME_init and NAME_step), fpm2.elf (+ every function fp2
calls and one checkpoint buffer) and fw.log (sizeof, the painted stack of step and restore); its
goals (GOALS_CHANNELS) too fail the run when unmet, but for CHANNEL_GOALS_REPORTED_ONLY (reported).
Prints the markdown tables, writes BUILD_DIR/footprint.md, .json and footprint_channels.json, and with
--update replaces the text between "<!-- cross-footprint:begin -->" and "<!-- cross-footprint:end -->" in each FILE.
Measured figures live in the docs pages only (README.md links them), so FILE must be under docs/.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

FIRMWARE = (("m7", "double"), ("m7", "float"), ("m4", "float"))
CPU = {"m7": ("Cortex-M7", "mps2-an500", 216e6), "m4": ("Cortex-M4F", "mps2-an386", 168e6)}
GOALS = {"flash": 16 * 1024, "ram": {"double": 2048, "float": 1024}, "stack": 512, "insn_m7": 2500,
         "insn_bound": 4000}
# Three R-50-sized channels in one C API, Cortex-M7 double: sizeof(NAME_t) and the flash the whole
# API adds (fpm2 over fpm0).
GOALS_CHANNELS = {"ram": 6 * 1024, "flash": 24 * 1024}
# Goals of the channels tabled and reported when unmet, but not failing the run: none (a goal put
# here while the generator cannot meet it is still tabled).
CHANNEL_GOALS_REPORTED_ONLY: tuple[str, ...] = ()
CHANNELS = ("m7", "double")
# Cycles per instruction assumed for the time bound: not measured (qemu counts instructions); a
# margin for flash wait states, FP latencies (a double divide or square root takes tens of cycles
# on an M7) and pipeline stalls over the 1 instruction per cycle of the estimate.
CPI_BOUND = 3
RATES = (200, 1000, 2000)
BEGIN, END = "<!-- cross-footprint:begin -->", "<!-- cross-footprint:end -->"
DOCS = Path(__file__).resolve().parent.parent / "docs"


def sections(elf: Path) -> dict[str, int]:
    out = subprocess.run(["arm-none-eabi-size", "-A", str(elf)], check=True, capture_output=True, text=True).stdout
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\S+)\s+(\d+)", out, re.M)}


def flash_ram(s: dict[str, int]) -> tuple[int, int]:
    return s.get(".text", 0) + s.get(".rodata", 0), s.get(".data", 0) + s.get(".bss", 0)


def log_values(log: Path) -> dict[str, int]:
    v = {}
    for line in log.read_text().splitlines():
        m = re.match(r"aofc-fw: (.*?) (\d+)$", line)
        if m:
            v[m.group(1)] = int(m.group(2))
    return v


STREAM_KEYS = ("steps", "ticks", "max ticks", "max at record", "max stack")


def streams(v: dict[str, int]) -> dict[str, dict[str, int]]:
    """The firmware's figures per stress stream (cross/fw/fw_main.c time_streams), in its order."""
    out: dict[str, dict[str, int]] = {}
    for key, value in v.items():
        m = re.match(r"stream (\w+) (" + "|".join(STREAM_KEYS) + ")$", key)
        if m:
            out.setdefault(m.group(1), {})[m.group(2)] = value
    return out


def static_stack(ci: Path | list[Path], root: str) -> tuple[int, list[str]]:
    """The deepest sum of frame sizes on a call path from root in a -fcallgraph-info=su graph (of
    several translation units: their graphs joined by title, a function's largest frame kept), and
    the callees it has no size for (library functions: not counted)."""
    size: dict[str, int | None] = {}
    edges: dict[str, set[str]] = {}
    for f in ci if isinstance(ci, list) else [ci]:
        text = f.read_text()
        for m in re.finditer(r'node: \{ title: "([^"]+)" label: "([^"]*)"', text):
            b = re.search(r"\\n(\d+) bytes \((static|dynamic[^)]*)\)", m.group(2))
            if b:
                size[m.group(1)] = max(int(b.group(1)), size.get(m.group(1)) or 0)
            else:
                size.setdefault(m.group(1), None)
        for m in re.finditer(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
            edges.setdefault(m.group(1), set()).add(m.group(2))
    unknown: set[str] = set()

    def depth(n, seen):
        own = size.get(n)
        if own is None:
            unknown.add(n.rsplit(":", 1)[-1])
            return 0
        return own + max((depth(c, seen | {n}) for c in edges.get(n, ()) if c not in seen), default=0)

    return depth(root, frozenset()), sorted(unknown)


VARIANTS = ("r50p", "r50a")  # cross/traces.py STREAMS: the designs the stress streams run on besides NAME


def measure(build: Path, name: str = "r50") -> list[dict]:
    rows = []
    for cpu, scalar in FIRMWARE:
        d = build / f"fw_{cpu}_{scalar}"
        f0, f1, f2 = (flash_ram(sections(d / f"fp{i}.elf")) for i in range(3))
        a1, a2 = (flash_ram(sections(d / "assert" / f"fp{i}.elf")) for i in (1, 2))
        v = log_values(d / "fw.log")
        per_tick = v["calibration instructions"] / v["calibration ticks"]
        insn = (v["ticks of the steps"] - v["ticks of the empty calls"]) * per_tick / v["timed steps"]
        insn_max = v["max ticks of one step"] * per_tick
        st, unknown = static_stack(d / f"{name}.ci", f"{name}_step")
        # The variants' step is the same code compiled again: its bound too.
        for variant in VARIANTS:
            st_v, unknown_v = static_stack(d / f"{variant}.ci", f"{variant}_step")
            st, unknown = max(st, st_v), sorted(set(unknown) | set(unknown_v))
        hz = CPU[cpu][2]
        per_stream = {k: {"steps": x["steps"], "insn_mean": x["ticks"] * per_tick / x["steps"],
                          "insn_max": x["max ticks"] * per_tick, "max_at_record": x["max at record"],
                          "stack": x["max stack"]} for k, x in streams(v).items()}
        worst = max(per_stream, key=lambda k: per_stream[k]["insn_max"])
        # A step timed at n ticks took fewer than (n + 1) ticks of instructions.
        bound = per_stream[worst]["insn_max"] + per_tick
        rows.append({
            "cpu": cpu, "scalar": scalar, "flash_step": f1[0] - f0[0], "flash_api": f2[0] - f0[0],
            "ram_step": f1[1] - f0[1], "ram_api": f2[1] - f0[1],
            "assert_flash_step": a1[0] - f0[0], "assert_flash_api": a2[0] - f0[0],
            "assert_ram_step": a1[1] - f0[1], "assert_ram_api": a2[1] - f0[1], "sizeof_t": v["sizeof(NAME_t)"],
            "sizeof_controller": v["sizeof(aofc::Controller)"], "sizeof_checkpoint": v["sizeof(NAME_checkpoint_t)"],
            "stack_static": st, "stack_static_unknown": unknown, "stack_painted": v["stack bytes step"],
            "stack_init": v["stack bytes init"], "stack_save": v["stack bytes save"],
            "stack_restore": v["stack bytes restore"], "insn": insn, "insn_max": insn_max,
            "insn_per_tick": per_tick, "steps": v["timed steps"], "clock_hz": hz,
            "us": insn / hz * 1e6, "load_200": insn * 200 / hz, "load_1k": insn * 1000 / hz,
            "streams": per_stream, "worst_stream": worst, "insn_bound": bound,
            "stack_streams": max(x["stack"] for x in per_stream.values()),
        })
    return rows


def measure_channels(build: Path) -> dict:
    """The three channels' figures on CHANNELS (cross/fw/fpm_main.c, cross/fw/fwm_main.c)."""
    cpu, scalar = CHANNELS
    d = build / f"fw_{cpu}_{scalar}" / "multi"
    f0, f1, f2 = (flash_ram(sections(d / f"fpm{i}.elf")) for i in range(3))
    v = log_values(d / "fw.log")
    # NAME_step's bound over the C layer's and the channels' graphs (the firmware compiles them apart).
    st, unknown = static_stack(sorted(d.glob("r50m*.ci")), "r50m_step")
    return {"cpu": cpu, "scalar": scalar, "channels": 3, "flash_step": f1[0] - f0[0], "flash_api": f2[0] - f0[0],
            "ram_step": f1[1] - f0[1], "ram_api": f2[1] - f0[1], "sizeof_t": v["sizeof(NAME_t)"],
            "sizeof_checkpoint": v["sizeof(NAME_checkpoint_t)"], "stack_step": v["stack bytes step"],
            "stack_restore": v["stack bytes restore"], "stack_static": st, "stack_static_unknown": unknown}


def channel_tables(c: dict) -> str:
    t = f"{CPU[c['cpu']][0]} {c['scalar']}"
    out = ["Three R-50-sized channels in one C API ([Several channels](#several-channels): `r50m`, the paper "
           "law under three tunings):", "",
           "| target | scalar | flash added: init + step / whole C API | RAM added: init + step / whole C API "
           "| sizeof(NAME_t) / sizeof(NAME_checkpoint_t) | step stack: static bound / painted | restore stack: "
           "painted |",
           "|---|---|---|---|---|---|---|",
           f"| {CPU[c['cpu']][0]} (`{CPU[c['cpu']][1]}`) | {c['scalar']} | {_kib(c['flash_step'])} / "
           f"{_kib(c['flash_api'])} | {c['ram_step']:,} B / {c['ram_api']:,} B | {c['sizeof_t']:,} B / "
           f"{c['sizeof_checkpoint']:,} B | {c['stack_static']} B / {c['stack_step']} B | {c['stack_restore']:,} B |",
           "", "| goal (three R-50-sized channels) | measured | met |", "|---|---|---|",
           f"| flash added by the whole C API ≤ {GOALS_CHANNELS['flash'] // 1024} KiB, {t} | {_kib(c['flash_api'])} "
           f"| {'yes' if c['flash_api'] <= GOALS_CHANNELS['flash'] else 'no'}"
           f"{' (reported, not failing the run)' if 'flash' in CHANNEL_GOALS_REPORTED_ONLY else ''} |",
           f"| RAM of the three controllers (sizeof(NAME_t)) ≤ {GOALS_CHANNELS['ram'] // 1024} KiB, {t} "
           f"| {c['sizeof_t']:,} B | {'yes' if c['sizeof_t'] <= GOALS_CHANNELS['ram'] else 'no'} |",
           f"| painted step stack ≤ its static bound, every callee sized, {t} | {c['stack_step']} B ≤ "
           f"{c['stack_static']} B | {'yes' if not _stack_unmet(c) else 'no'} |"]
    return "\n".join(out) + "\n"


def channel_unmet(c: dict, enforced: bool = True) -> list[str]:
    """The channels' goals not met: those that fail the run (enforced), or those only reported."""
    t = f"{CPU[c['cpu']][0]} {c['scalar']}, three channels"
    checks = [("flash", "flash of the whole C API", c["flash_api"]), ("ram", "RAM of the controllers", c["sizeof_t"])]
    out = [f"{t}: {what} {value:,} > {GOALS_CHANNELS[key]:,}" for key, what, value in checks
           if value > GOALS_CHANNELS[key] and (key not in CHANNEL_GOALS_REPORTED_ONLY) == enforced]
    return out + ([f"{t}: {m}" for m in _stack_unmet(c)] if enforced else [])


def _stack_unmet(c: dict) -> list[str]:
    """The step stack's checks: the painted figure within the static bound, the bound complete."""
    out = []
    if c["stack_step"] > c["stack_static"]:
        out.append(f"painted step stack {c['stack_step']} > the static bound {c['stack_static']}")
    if c["stack_static_unknown"]:
        out.append(f"callees the static stack bound cannot size: {', '.join(c['stack_static_unknown'])}")
    return out


def _kib(b: int) -> str:
    return f"{b:,} B ({b / 1024:.1f} KiB)"


def tables(rows: list[dict]) -> str:
    out = ["| target | scalar | flash added: init + step / whole C API | RAM added: init + step / whole C API "
           "| sizeof(NAME_t) (aofc::Controller) | step stack: static / painted | instructions per step: mean (max) |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        name, machine, _ = CPU[r["cpu"]]
        out.append(f"| {name} (`{machine}`) | {r['scalar']} | {_kib(r['flash_step'])} / {_kib(r['flash_api'])} "
                   f"| {r['ram_step']:,} B / {r['ram_api']:,} B | {r['sizeof_t']:,} B ({r['sizeof_controller']:,} B) "
                   f"| {r['stack_static']} B / {r['stack_painted']} B | {r['insn']:,.0f} ({r['insn_max']:,.0f}) |")
    out += ["", "| target | scalar | clock (estimate: 1 instruction per cycle) | time per step | CPU at 200 Hz | "
            "CPU at 1 kHz |", "|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {CPU[r['cpu']][0]} | {r['scalar']} | {r['clock_hz'] / 1e6:.0f} MHz | {r['us']:.1f} µs "
                   f"| {100 * r['load_200']:.2f} % | {100 * r['load_1k']:.2f} % |")
    out += ["", "| goal (R-50 design) | measured | met |", "|---|---|---|"]
    for r in rows:
        t = f"{CPU[r['cpu']][0]} {r['scalar']}"
        ram_goal = GOALS["ram"][r["scalar"]]
        out.append(f"| flash ≤ 16 KiB, {t} | {_kib(r['flash_step'])} init + step, {_kib(r['flash_api'])} whole API "
                   f"| {'yes' if r['flash_step'] <= GOALS['flash'] else 'no'} / "
                   f"{'yes' if r['flash_api'] <= GOALS['flash'] else 'no'} |")
        out.append(f"| RAM of one controller ≤ {ram_goal // 1024} KiB, {t} | {r['sizeof_t']:,} B "
                   f"| {'yes' if r['sizeof_t'] <= ram_goal else 'no'} |")
        out.append(f"| step stack ≤ 512 B, {t} | {r['stack_painted']} B painted ({r['stack_static']} B static) "
                   f"| {'yes' if max(r['stack_painted'], r['stack_static']) <= GOALS['stack'] else 'no'} |")
        if r["cpu"] == "m7":
            out.append(f"| ≤ 2,500 instructions per step on the M7, {r['scalar']} | {r['insn']:,.0f} "
                       f"| {'yes' if r['insn'] <= GOALS['insn_m7'] else 'no'} |")
    out += ["", "| target | scalar | generated code with -DNDEBUG: flash init + step / whole C API, RAM "
            "| without -DNDEBUG | equal |", "|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {CPU[r['cpu']][0]} | {r['scalar']} | {r['flash_step']:,} / {r['flash_api']:,} B, "
                   f"{r['ram_api']:,} B | {r['assert_flash_step']:,} / {r['assert_flash_api']:,} B, "
                   f"{r['assert_ram_api']:,} B | {'yes' if not ndebug_differs(r) else 'NO'} |")
    names = list(rows[0]["streams"])
    out += ["", "Worst case per step over the stress streams (instructions through the C API, call included: "
            "the largest single step, to a tick; mean in brackets):", "",
            "| stream | steps | " + " | ".join(f"{CPU[r['cpu']][0]} {r['scalar']}" for r in rows) + " |",
            "|---|--:|" + "--:|" * len(rows)]
    for k in names:
        out.append(f"| {k} | {rows[0]['streams'][k]['steps']:,} | " + " | ".join(
            f"{r['streams'][k]['insn_max']:,.0f} ({r['streams'][k]['insn_mean']:,.0f})" for r in rows) + " |")
    out += ["", f"| target | scalar | worst stream | bound (worst + 1 tick) | step stack: static bound / painted, "
            f"every stream | time bound at 1 / {CPI_BOUND} cycles per instruction | share of the period at "
            + " / ".join(_hz(f) for f in RATES) + f", {CPI_BOUND} cycles per instruction |",
            "|---|---|---|--:|---|---|---|"]
    for r in rows:
        t1 = r["insn_bound"] / r["clock_hz"]
        out.append(f"| {CPU[r['cpu']][0]} at {r['clock_hz'] / 1e6:.0f} MHz | {r['scalar']} | {r['worst_stream']} "
                   f"| {r['insn_bound']:,.0f} | {r['stack_static']} B / {r['stack_streams']} B "
                   f"| {1e6 * t1:.1f} / {1e6 * t1 * CPI_BOUND:.1f} µs | "
                   + " / ".join(f"{100 * t1 * CPI_BOUND * f:.2f} %" for f in RATES) + " |")
    out += ["", "| goal (every target) | met |", "|---|---|"]
    out.append(f"| worst-case bound ≤ {GOALS['insn_bound']:,} instructions per step | "
               + ", ".join(f"{CPU[r['cpu']][0]} {r['scalar']} {r['insn_bound']:,.0f}: "
                           f"{'yes' if r['insn_bound'] <= GOALS['insn_bound'] else 'no'}" for r in rows) + " |")
    out.append(f"| painted step stack ≤ the static bound ≤ {GOALS['stack']} B, every stream | "
               + ", ".join(f"{CPU[r['cpu']][0]} {r['scalar']}: "
                           f"{'yes' if r['stack_streams'] <= r['stack_static'] <= GOALS['stack'] else 'no'}"
                           for r in rows) + " |")
    unknown = sorted({u for r in rows for u in r["stack_static_unknown"]})
    if unknown:
        out += ["", f"Static stack: the call graph's deepest path from NAME_step; library callees not counted: "
                f"{', '.join(unknown)}."]
    return "\n".join(out) + "\n"


def _hz(f: int) -> str:
    return f"{f // 1000} kHz" if f >= 1000 else f"{f} Hz"


def unmet(rows: list[dict]) -> list[str]:
    """Every goal of the tables not met, named with its figure: make cross fails on any."""
    bad = []
    for r in rows:
        t = f"{CPU[r['cpu']][0]} {r['scalar']}"
        checks = [("flash of init + step", r["flash_step"], GOALS["flash"]),
                  ("flash of the whole C API", r["flash_api"], GOALS["flash"]),
                  ("RAM of one controller", r["sizeof_t"], GOALS["ram"][r["scalar"]]),
                  ("static step stack", r["stack_static"], GOALS["stack"]),
                  ("painted step stack (every stream) over the static bound", r["stack_streams"], r["stack_static"]),
                  ("painted step stack (traces) over the static bound", r["stack_painted"], r["stack_static"]),
                  ("worst-case instructions per step (bound)", r["insn_bound"], GOALS["insn_bound"]),
                  # a callee without a frame size in the call graph: the static figure would not bound
                  ("callees the static stack bound cannot size", len(r["stack_static_unknown"]), 0)]
        if r["cpu"] == "m7":
            checks.append(("mean instructions per step", r["insn"], GOALS["insn_m7"]))
        bad += [f"{t}: {what} {value:,.0f} > {goal:,.0f}" for what, value, goal in checks if value > goal]
    return bad


def ndebug_differs(r: dict) -> list[str]:
    """The figures in which the images with and without -DNDEBUG differ."""
    return [k for k in ("flash_step", "flash_api", "ram_step", "ram_api") if r[k] != r[f"assert_{k}"]]


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    build = Path(argv[0])
    rows = measure(build)
    channels = measure_channels(build)
    md = tables(rows) + "\n" + channel_tables(channels)
    (build / "footprint.md").write_text(md)
    (build / "footprint.json").write_text(json.dumps(rows, indent=1) + "\n")
    (build / "footprint_channels.json").write_text(json.dumps(channels, indent=1) + "\n")
    print(md, end="")
    if len(argv) > 1 and argv[1] == "--update":
        for f in argv[2:] or [str(DOCS / "deploy.md")]:
            p = Path(f)
            if DOCS not in p.resolve().parents:
                # The front page holds no measured figures: they go stale there unseen.
                print(f"footprint: {f} is not a page under docs/; tables are written into docs only", file=sys.stderr)
                return 1
            text = p.read_text()
            if BEGIN not in text or END not in text:
                print(f"footprint: {f} has no {BEGIN} ... {END} block", file=sys.stderr)
                return 1
            head, rest = text.split(BEGIN, 1)
            p.write_text(head + BEGIN + "\n" + md + END + rest.split(END, 1)[1])
            print(f"footprint: tables written into {f}")
    rc = 0
    bad = [f"{r['cpu']} {r['scalar']}: {', '.join(ndebug_differs(r))}" for r in rows if ndebug_differs(r)]
    if bad:
        print(f"footprint: the generated code's footprint depends on NDEBUG ({'; '.join(bad)})", file=sys.stderr)
        rc = 1
    for b in unmet(rows) + channel_unmet(channels):
        print(f"footprint: goal not met: {b}", file=sys.stderr)
        rc = 1
    for b in channel_unmet(channels, enforced=False):
        print(f"footprint: goal not met (reported, not failing the run: CHANNEL_GOALS_REPORTED_ONLY): {b}",
              file=sys.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
