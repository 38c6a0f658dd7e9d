"""The Python and the C++ text readers on one corpus: the same verdict, and the same message, per file.

Writes valid design and checkpoint files and broken ones (truncated; a renamed, unknown, repeated,
dropped-and-repeated or swapped entry; huge, infinite, NaN, negative, fractional and underscored
counts and header words; bad sizes; bad numbers; empty files; random edits), reads each with
``aofc_rt.design_text`` / ``aofc_rt.checkpoint`` (then ``Controller``/``set_state``) and with
``text_readers`` (``cpp/tools``, then ``init``/``set_state``), and counts every file on which
they differ. Also: a checkpoint written to /dev/full is reported as failed, and Python's save_text
writes atomically (fsync before the rename, the umask's mode, no temporary left on a failure).
    python text_reader_files.py TEXT_READERS WORKDIR
"""
from __future__ import annotations

import os
import pathlib
import random
import shutil
import stat
import subprocess
import sys

import numpy as np

from aofc_rt import Controller, checkpoint, r50, spec
from aofc_rt.design import Design
from aofc_rt.reference import Controller as ReferenceController

# Where the two readers refuse alike but cannot say the same: Python refuses a file that is not
# ASCII as a whole, C++ the word that holds the byte.
VERDICT_ONLY = ("nonascii",)
# C++ reads one instantiation's dimensions (R50); Python any, and refuses a file of other ones at
# the first entry whose size differs (a design), or against the design given (a checkpoint).
OTHER_DIMS = ": header: dimensions differ from "

WEIRD = ["1_0", "0x10", "0x1p3", "nan(1)", "1e150", "-1e150", "1e400", "inf", "-inf", "+INF", "Infinity", "nan",
         "-nan", "2.5", "-1", "-0", "+6", "06", "6.", ".5", "1.5e", "e5", ".", "", "1e9", "1000000001",
         "4294967302", "2147483648", "99999999999999999999999", "0", "1", "\x1c", "\x00", "1,5"]


def design_verdict(path):
    try:
        Design.load_text(path)
    except ValueError as exc:
        return str(exc)
    return "ok"


def checkpoint_verdict(path, design):
    try:
        _, state = checkpoint.load_text(path, design)
        Controller(design).set_state(state)
    except ValueError as exc:
        msg = str(exc)
        if msg.startswith(str(path) + ":"):
            return msg
        field, _, condition = msg.partition(": ")  # set_state's "field: condition"
        names = [e.name for e in spec.STATE]
        line = names.index(field) + 2 if field in names else 1
        return f"{path}:{line}: {field}: {condition}"
    return "ok"


def cpp_verdicts(tool, args, files):
    """(stage, message) per file: stage ok, read, init or set_state."""
    out = subprocess.run([tool, *args, *map(str, files)], check=True, capture_output=True, text=True,
                         encoding="utf-8", errors="backslashreplace").stdout
    got = {}
    for line in out.split("\n"):
        if line:
            name, stage, message = line.split("\t", 2)
            got[name] = (stage, "ok" if stage == "ok" else message)
    return [got.get(str(f), ("none", "no answer")) for f in files]


def agree(path, py, cpp):
    """The same verdict and message; where C++ refuses other dimensions, Python refuses at the first
    entry of another size or against the design (never at a header word C++ would name)."""
    stage, c = cpp
    if (py == "ok") != (c == "ok"):
        return False
    if py == "ok" or any(path.stem.startswith(v) for v in VERDICT_ONLY):
        return True
    if OTHER_DIMS in c:
        return OTHER_DIMS in py or not py.startswith(f"{path}:1: ")
    # The reference's validate adds the value to two of its conditions.
    return py == c or (stage == "init" and py.startswith(c + ", got "))


def edits(lines, rng, names):
    """Named variants of a file given as its lines (line 0 the header, then one per entry)."""
    n = len(names)
    out = {}
    for k in range(0, n + 1):
        out[f"truncated_{k}_lines"] = lines[:k]
    text = "\n".join(lines) + "\n"
    for cut in sorted(rng.sample(range(1, len(text) - 1), 40)):
        out[f"truncated_at_byte_{cut}"] = text[:cut]
    for i in range(n):
        w = lines[i + 1].split(" ")
        out[f"renamed_{names[i]}"] = lines[:i + 1] + [" ".join([w[0] + "_x", *w[1:]])] + lines[i + 2:]
        out[f"repeated_{names[i]}"] = lines[:i + 2] + [lines[i + 1]] + lines[i + 2:]
        j = (i + 7) % n  # drop one, repeat another: the count of lines stays right
        dropped = lines[:i + 1] + lines[i + 2:]
        out[f"dropped_{names[i]}_repeated_{names[j]}"] = dropped[:j + 1] + [lines[j + 1]] + dropped[j + 1:]
        out[f"unknown_before_{names[i]}"] = lines[:i + 1] + [" ".join(["no_such_field", *w[1:]])] + lines[i + 1:]
        if i + 1 < n:
            out[f"swapped_{names[i]}"] = lines[:i + 1] + [lines[i + 2], lines[i + 1]] + lines[i + 3:]
    out["unknown_at_end"] = lines + ["no_such_field 1 1 0.0"]
    out["blank_line_inside"] = lines[:5] + [""] + lines[5:]
    out["blank_line_at_end"] = lines + [""]
    out["crlf"] = [x + "\r" for x in lines]
    out["tabs"] = [x.replace(" ", "\t") for x in lines]
    out["double_spaces"] = [x.replace(" ", "  ") + " " for x in lines]
    out["file_separator_as_space"] = [lines[0]] + [lines[1].replace(" ", "\x1c", 1)] + lines[2:]
    out["nonascii"] = [lines[0]] + [lines[1].replace(" ", "\xa0", 1)] + lines[2:]
    out["empty"] = []
    out["only_newline"] = [""]
    for i in range(n):  # every entry: a value too many, one too few, the size transposed or as a product
        w = lines[i + 1].split(" ")
        rows, cols = w[1], w[2]
        out[f"extra_value_{names[i]}"] = _set(lines, i, w + ["0.0"])
        out[f"no_size_{names[i]}"] = _set(lines, i, w[:2])
        if len(w) > 3:
            out[f"missing_value_{names[i]}"] = _set(lines, i, w[:-1])
        if rows != cols:
            out[f"transposed_{names[i]}"] = _set(lines, i, [w[0], cols, rows, *w[3:]])
        if cols != "1":
            out[f"as_column_{names[i]}"] = _set(lines, i, [w[0], str(int(rows) * int(cols)), "1", *w[3:]])
        out[f"negative_size_{names[i]}"] = _set(lines, i, [w[0], "-" + rows, "-" + cols, *w[3:]])
        out[f"leading_zero_size_{names[i]}"] = _set(lines, i, [w[0], "0" + rows, cols, *w[3:]])
        out[f"underscore_size_{names[i]}"] = _set(lines, i, [w[0], rows, cols + "_0" if cols != "0" else "0_0",
                                                           *w[3:]])
        if len(w) > 3:
            for t, tok in enumerate(WEIRD):
                out[f"value_{names[i]}_{t}"] = _set(lines, i, [*w[:3], tok, *w[4:]])
    for k in range(300):  # random edits, a few at a time
        x = [line.split(" ") for line in lines]
        for _ in range(rng.randint(1, 3)):
            r = rng.randrange(len(x))
            op = rng.randrange(5)
            if op == 0 and len(x[r]) > 1:
                x[r][rng.randrange(len(x[r]))] = rng.choice(WEIRD)
            elif op == 1 and len(x[r]) > 1:
                del x[r][rng.randrange(len(x[r]))]
            elif op == 2:
                x.insert(r, list(x[rng.randrange(len(x))]))
            elif op == 3 and len(x) > 1:
                del x[r]
            else:
                s = rng.randrange(len(x))
                x[r], x[s] = x[s], x[r]
        out[f"random_{k}"] = [" ".join(w) for w in x]
    return out


def _set(lines, i, w):
    return lines[:i + 1] + [" ".join(w)] + lines[i + 2:]


def write_corpus(folder, variants):
    folder.mkdir(parents=True, exist_ok=True)
    files = []
    for name, x in variants.items():
        path = folder / f"{name}.txt"
        text = "\n".join(x) + ("\n" if x and name not in ("only_newline",) and not name.startswith("truncated_at")
                               else "")
        path.write_bytes(text.encode("utf-8") if name == "nonascii" else text.encode("latin-1"))
        files.append(path)
    return files


def compare(kind, files, py, cpp):
    failures, accepted = 0, {}
    for f, p, c in zip(files, py, cpp):
        group = f.stem.split("_")[0]
        accepted.setdefault(group, [0, 0, 0])
        accepted[group][0] += 1
        accepted[group][1] += p == "ok"
        accepted[group][2] += c[1] == "ok"
        if not agree(f, p, c):
            failures += 1
            if failures <= 12:
                print(f"{kind} {f.name}:\n  Python: {p!r}\n  C++:    {c[1]!r}")
    print(f"{kind} files: {len(files)}, {failures} verdicts or messages differ; per group (files, accepted by "
          f"Python, accepted by C++): " + ", ".join(f"{g} {v}" for g, v in sorted(accepted.items())))
    return failures, accepted


def atomic_problems(folder, design):
    """What save_text (design and checkpoint) gets wrong of an atomic write, as a list."""
    shutil.rmtree(folder, ignore_errors=True)  # a fresh folder: only this run's files in it
    folder.mkdir(parents=True)
    state = Controller(design).state()
    problems = []
    for label, save in (("design", design.save_text), ("checkpoint", lambda p: checkpoint.save_text(state, design, p))):
        path = folder / label
        path.write_text("old\n")
        calls = []
        fsync, replace = os.fsync, os.replace
        os.fsync = lambda fd: calls.append("fsync") or fsync(fd)
        os.replace = lambda a, b: calls.append("replace") or replace(a, b)
        mask = os.umask(0o027)
        try:
            save(path)
        finally:
            os.umask(mask)
            os.fsync, os.replace = fsync, replace
        if calls[:2] != ["fsync", "replace"]:
            problems.append(f"{label}: {calls}, not the data on disk before the rename")
        if stat.S_IMODE(path.stat().st_mode) != 0o640:
            problems.append(f"{label}: mode {stat.S_IMODE(path.stat().st_mode):o} under umask 027")

        def full(fd):
            raise OSError(28, "No space left on device")
        path.write_text("old\n")
        os.fsync = full
        try:
            save(path)
            problems.append(f"{label}: a failed fsync not reported")
        except OSError:
            pass
        finally:
            os.fsync = fsync
        if path.read_text() != "old\n":
            problems.append(f"{label}: the old file changed by a failed save")
        left = sorted(set(os.listdir(folder)) - {"design", "checkpoint"})
        if left:
            problems.append(f"{label}: {left} left behind by a failed save")
    return problems


def main(tool: str, work: str) -> int:
    out = pathlib.Path(work)
    out.mkdir(parents=True, exist_ok=True)
    rng = random.Random(32)
    failures = 0
    designs = {"paper": r50.paper_design(), "composite": r50.paper_design(adaptation="composite")}
    for label, design in designs.items():
        base = out / f"{label}.design"
        design.save_text(base)
        lines = base.read_text().split("\n")[:-1]
        files = [base, *write_corpus(out / f"design_{label}", edits(lines, rng, spec.PARAM_NAMES))]
        header = lines[0].split(" ")
        more = {}
        for i, name in enumerate(("r", "n_c", "n_ybar", "n1", "n2", "dt")):
            for t, tok in enumerate(WEIRD + ["3", "5", "0.005"]):
                more[f"header_{name}_{t}"] = [" ".join([*header[:2 + i], tok, *header[3 + i:]])] + lines[1:]
        more["header_version_01"] = [lines[0].replace(" 1 ", " 01 ", 1)] + lines[1:]
        more["header_magic"] = [lines[0].replace("aofc-design", "aofc-checkpoint")] + lines[1:]
        more["header_no_dt"] = [" ".join(header[:-1])] + lines[1:]
        more["header_extra_word"] = [lines[0] + " 7"] + lines[1:]
        files += write_corpus(out / f"design_{label}_header", more)
        py = [design_verdict(f) for f in files]
        cpp = cpp_verdicts(tool, ["design"], files)
        n, acc = compare(f"design ({label})", files, py, cpp)
        failures += n
        failures += py[0] != "ok" or cpp[0][1] != "ok"
        dropped = acc.get("dropped", [0, 0, 0])
        print(f"design ({label}): of {dropped[0]} dropped+repeated files, {dropped[2]} pass C++ read_design and "
              f"init, {dropped[1]} Python's load_text")
        failures += dropped[1] + dropped[2] + acc["repeated"][1] + acc["repeated"][2] + acc["renamed"][1] + \
            acc["renamed"][2] + acc["unknown"][1] + acc["unknown"][2] + acc["swapped"][1] + acc["swapped"][2]

        # Checkpoints of this design: one from the reference, one that C++ wrote.
        ref = ReferenceController(design)
        r = np.random.default_rng(5)
        for k in range(300):
            ref.step(0.1 * np.sign(np.sin(0.02 * k)), r.normal(0, 0.03), [r.normal(0, 0.2)])
        py_ckpt, cpp_ckpt = out / f"{label}_python.ckpt", out / f"{label}_cpp.ckpt"
        checkpoint.save_text(ref.state(), design, py_ckpt)
        subprocess.run([tool, "write-checkpoint", str(base), str(cpp_ckpt)], check=True)
        clines = py_ckpt.read_text().split("\n")[:-1]
        names = [e.name for e in spec.STATE]
        files = [py_ckpt, cpp_ckpt, *write_corpus(out / f"checkpoint_{label}", edits(clines, rng, names))]
        header = clines[0].split(" ")
        more = {}
        keys = ("r", "n_c", "n_ybar", "n1", "n2", "nn_spacing", "act_delay", "filter_order")
        for i, name in enumerate(keys):
            for t, tok in enumerate(WEIRD + ["2", "3", "6", "65"]):
                if 2 + i < len(header) or name == "filter_order":
                    h = [*header[:2 + i], tok, *header[3 + i:]] if 2 + i < len(header) else [*header, tok]
                    more[f"header_{name}_{t}"] = [" ".join(h)] + clines[1:]
        more["header_magic"] = [clines[0].replace("aofc-checkpoint", "aofc-design")] + clines[1:]
        more["header_eleven_words"] = [clines[0] + " 0 0" if len(header) == 9 else clines[0] + " 0"] + clines[1:]
        files += write_corpus(out / f"checkpoint_{label}_header", more)
        py = [checkpoint_verdict(f, design) for f in files]
        cpp = cpp_verdicts(tool, ["checkpoint", str(base)], files)
        n, acc = compare(f"checkpoint ({label})", files, py, cpp)
        failures += n
        failures += any(v != "ok" for v in (*py[:2], *(c[1] for c in cpp[:2])))
        failures += acc["dropped"][1] + acc["dropped"][2] + acc["repeated"][1] + acc["repeated"][2]
        print(f"checkpoint ({label}): of {acc['dropped'][0]} dropped+repeated files, {acc['dropped'][2]} pass C++ "
              f"read_checkpoint and set_state, {acc['dropped'][1]} Python's load_text and set_state")

    # A full disk: the last buffer's write fails at the close, and write_checkpoint says so.
    if pathlib.Path("/dev/full").exists():
        p = subprocess.run([tool, "write-checkpoint", str(out / "paper.design"), "/dev/full"], capture_output=True,
                           text=True)
        ok = p.returncode == 1 and "write failed: /dev/full" in p.stderr
        print(f"write_checkpoint to /dev/full: exit {p.returncode}, {p.stderr.strip()!r}")
        failures += not ok
    problems = atomic_problems(out / "atomic", designs["paper"])
    print(f"save_text, atomic: {problems or 'fsync before rename, mode 0640 under umask 027, nothing left on failure'}")
    failures += len(problems)
    print(f"{1 if failures == 0 else 0} passed, {0 if failures == 0 else 1} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
