"""The design and checkpoint text readers (aofc_rt.design_text, aofc_rt.checkpoint): every refusal
is one error type (a ValueError naming the file, the line and the field), never a TypeError or an
IndexError; the files are written atomically. The same files through the C++ readers, verdict for
verdict: tests/cpp/text_reader_files.py (ctest text_readers)."""
from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import bits

from aofc_rt import Controller, checkpoint, design_text, r50, spec
from aofc_rt.design import Design
from aofc_rt.design_text import TextFileError


@pytest.fixture(scope="module")
def design():
    return r50.paper_design()


@pytest.fixture
def files(design, tmp_path):
    d, c = tmp_path / "r50.design", tmp_path / "r50.ckpt"
    design.save_text(d)
    ctl = Controller(design)
    for k in range(40):
        ctl.step(0.1, 0.001 * k, [0.01 * k])
    checkpoint.save_text(ctl.state(), design, c)
    return d, c


def _edit(path, line, new):
    lines = path.read_text().split("\n")
    lines[line - 1] = new
    path.write_text("\n".join(lines))


def _refused(path, line, field, match, design=None, load=None):
    if load is None and path.suffix == ".design":
        load = Design.load_text
    elif load is None:
        load = checkpoint.load_text if design is None else lambda p: checkpoint.load_text(p, design)
    with pytest.raises(TextFileError, match=match) as info:
        load(path)
    assert isinstance(info.value, ValueError)
    assert (info.value.path, info.value.line, info.value.field) == (str(path), line, field), str(info.value)
    assert str(info.value).startswith(f"{path}:{line}: {field}: ")


@pytest.mark.parametrize("tok", ["2147483648", "4294967299", "99999999999999999999999", "1" * 5000, "-1", "3.0",
                                 "1_0", "+", "0x3", "32768"])
@pytest.mark.parametrize("which", ["design", "checkpoint"])
def test_header_words_beyond_the_bound_are_refused_as_cpp_refuses_them(files, which, tok):
    path = files[0] if which == "design" else files[1]
    words = path.read_text().split("\n")[0].split(" ")
    _edit(path, 1, " ".join([*words[:2], tok, *words[3:]]))
    _refused(path, 1, "r", rf"^.*:1: r: must be a whole number in \[0, 32767\], got '{tok[:50]}")


def test_header_word_at_the_bound_reads_then_fails_on_sizes_only(files):
    d, c = files
    words = d.read_text().split("\n")[0].split(" ")
    _edit(d, 1, " ".join([*words[:5], "32767", *words[6:]]))  # n1 at the bound: sized, no overflow
    with pytest.raises(TextFileError, match=r":21: mu_scale: expected size 65532 1, got '8 1'"):
        Design.load_text(d)


def test_export_cli_refuses_a_huge_header_word_in_one_line(files, tmp_path):
    d = files[0]
    words = d.read_text().split("\n")[0].split(" ")
    _edit(d, 1, " ".join([*words[:2], str(2**31), *words[3:]]))
    p = subprocess.run([sys.executable, "-m", "aofc_rt.export", str(d), "--name", "r50", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert p.returncode == 1 and "Traceback" not in p.stderr, p.stderr
    want = f"{d}:1: r: must be a whole number in [0, 32767], got '2147483648'"
    assert p.stderr.strip() == f"aofc_rt.export: error: {want}"


@pytest.mark.parametrize("tok,problem", [("1_0", "not a number: '1_0'"), ("6_0", "not a number: '6_0'"),
                                         ("0x6", "not a number: '0x6'"), ("nan(1)", "not a number: 'nan(1)'"),
                                         ("1e150", "must be a whole number"), ("inf", "must be a whole number"),
                                         ("nan", "must be a whole number"), ("2.5", "must be a whole number"),
                                         ("1000000001", "must be a whole number")])
def test_counts_are_whole_decimal_numbers_as_in_cpp(files, tok, problem):
    d = files[0]
    line = spec.PARAM_NAMES.index("act_delay") + 2
    _edit(d, line, f"act_delay 1 1 {tok}")
    _refused(d, line, "act_delay", problem.replace("(", r"\(").replace(")", r"\)") + "$")


def test_values_with_underscores_are_refused_in_checkpoints_too(files, design):
    c = files[1]
    w = c.read_text().split("\n")[1].split(" ")
    _edit(c, 2, " ".join([*w[:3], "1_0", *w[4:]]))
    _refused(c, 2, "x_rm", r"not a number: '1_0'$")


@pytest.mark.parametrize("text", ["", "\n"])
@pytest.mark.req("CKPT-FILES")
def test_empty_checkpoint_file_is_a_clear_error(tmp_path, text):
    p = tmp_path / "empty.ckpt"
    p.write_text(text)
    match = "header: missing: the file is empty" if not text else "header: not an aofc-checkpoint file"
    _refused(p, 1, "header", match, load=checkpoint.load_text)


def test_missing_checkpoint_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such checkpoint file"):
        checkpoint.load_text(tmp_path / "nope.ckpt")


@pytest.mark.parametrize("size", ["40 1", "1 40", "5 8", "08 5", "-8 -5", "8 5 extra"])
@pytest.mark.req("CKPT-FILES")
def test_checkpoint_rows_and_columns_are_checked_exactly(files, design, size):
    c = files[1]
    line = [e.name for e in spec.STATE].index("V") + 2
    w = c.read_text().split("\n")[line - 1].split(" ")
    _edit(c, line, " ".join(["V", size, *w[3:]]))
    if size == "08 5":  # the same number, as strtol reads it
        checkpoint.load_text(c)
        return
    _refused(c, line, "V", "expected size 8 5" if size != "8 5 extra" else "expected 40 values, got 41$")


def test_checkpoint_entry_with_a_value_too_many_is_refused(files, design):
    c = files[1]
    line = [e.name for e in spec.STATE].index("W") + 2
    _edit(c, line, c.read_text().split("\n")[line - 1] + " 0.0")
    _refused(c, line, "W", "expected 6 values, got 7$")


def test_design_rows_and_columns_equal_as_numbers_not_as_text(files, design):
    d = files[0]
    line = spec.PARAM_NAMES.index("Gamma_rm") + 2
    w = d.read_text().split("\n")[line - 1].split(" ")
    _edit(d, line, " ".join(["Gamma_rm", "03", "2", *w[3:]]))
    back = Design.load_text(d)
    assert np.array_equal(bits(back.params["Gamma_rm"]), bits(design.params["Gamma_rm"]))
    _edit(d, line, " ".join(["Gamma_rm", "6", "1", *w[3:]]))
    _refused(d, line, "Gamma_rm", r"expected size 3 2, got '6 1'$")


@pytest.mark.parametrize("which", ["design", "checkpoint"])
def test_missing_repeated_and_unknown_entries_are_named(files, which):
    design = None
    path = files[0] if which == "design" else files[1]
    names = list(spec.PARAM_NAMES) if which == "design" else [e.name for e in spec.STATE]
    original = path.read_text()
    lines = original.split("\n")
    lines.insert(4, lines[3])  # entry 2 (line 4) again on line 5: entry 3 is expected there
    path.write_text("\n".join(lines))
    _refused(path, 5, names[3], rf"expected this field, got '{names[2]}' \(repeated: it is on line 4\)$", design)
    lines = original.split("\n")
    del lines[3]  # entry 2 dropped: line 4 holds entry 3
    lines.insert(10, lines[9])  # and another repeated, so that the count of lines is right
    path.write_text("\n".join(lines))
    _refused(path, 4, names[2], rf"missing: this line holds '{names[3]}', a later field$", design)
    lines = original.split("\n")
    lines[3] = lines[3].replace(names[2], "no_such", 1)
    path.write_text("\n".join(lines))
    _refused(path, 4, names[2], r"expected this field, got 'no_such' \(no such field\)$", design)
    path.write_text(original + "extra 1 1 0\n")
    _refused(path, len(names) + 2, "extra", "unexpected: every field has been read$", design)
    path.write_text("\n".join(original.split("\n")[:7]) + "\n")
    _refused(path, 8, names[6], r"missing: the file ends early \(truncated\?\)$", design)


def test_checkpoint_of_another_design_is_refused_given_the_design(files, design):
    c = files[1]
    other = r50.paper_design(adaptation="composite")
    _refused(c, 1, "filter_order", "checkpoint taken under another filter order$", other)
    header, state = checkpoint.load_text(c, design)
    assert header["nn_spacing"] == design.nn_spacing and set(state) == {e.name for e in spec.STATE}


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o002])
@pytest.mark.parametrize("which", ["design", "checkpoint"])
def test_save_text_honours_the_umask(design, tmp_path, which, mask):
    path = tmp_path / "f"
    old = os.umask(mask)
    try:
        if which == "design":
            design.save_text(path)
        else:
            checkpoint.save_text(Controller(design).state(), design, path)
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
    assert os.listdir(tmp_path) == ["f"]


@pytest.mark.parametrize("which", ["design", "checkpoint"])
def test_save_text_is_atomic_and_leaves_no_temporary(design, tmp_path, monkeypatch, which):
    """The new file is complete and on disk before it replaces the old one; a failure (here the
    fsync) leaves the old file whole and removes the temporary."""
    path = tmp_path / "f"
    path.write_text("the old file\n")

    def save():
        if which == "design":
            design.save_text(path)
        else:
            checkpoint.save_text(Controller(design).state(), design, path)

    seen = []
    real_replace, real_fsync = os.replace, os.fsync

    def replace(src, dst):
        seen.append((os.path.dirname(src) == str(tmp_path), Path(src).read_text(), Path(dst).read_text()))
        real_replace(src, dst)
    monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(os, "fsync", lambda fd: seen.append("fsync") or real_fsync(fd))
    save()
    assert seen[0] == "fsync", "flushed to disk before the rename"
    same_folder, new, old = seen[1]
    assert same_folder and old == "the old file\n" and new == path.read_text() and new.endswith("\n")
    assert os.listdir(tmp_path) == ["f"]

    def fail(fd):
        raise OSError(28, "No space left on device")
    path.write_text("the old file\n")
    monkeypatch.setattr(os, "fsync", fail)
    with pytest.raises(OSError, match="No space left"):
        save()
    assert path.read_text() == "the old file\n" and os.listdir(tmp_path) == ["f"]


def test_save_text_into_a_directory_fails_and_leaves_no_temporary(design, tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(OSError):
        design.save_text(tmp_path / "d")
    assert os.listdir(tmp_path) == ["d"] and os.listdir(tmp_path / "d") == []


def test_one_error_type_for_both_files():
    assert checkpoint.TextFileError is design_text.TextFileError
    assert issubclass(TextFileError, ValueError)


def test_files_written_round_trip_bit_for_bit(files, design):
    d, c = files
    back = Design.load_text(d)
    for k in design.params:
        assert np.array_equal(bits(back.params[k]), bits(design.params[k])), k
    header, state = checkpoint.load_text(c)
    a = Controller(design)
    a.set_state(state)
    for k, v in a.state().items():
        assert np.array_equal(bits(v), bits(state[k])), k
