"""Every command that README.md and docs/*.md show runs, so the pages cannot drift from the code.

A page's fenced blocks are read by their info string:

- ``python``: executed in order in one namespace per page (like a notebook), in a fresh folder;
- ``bash``, ``sh``, ``shell``, ``console`` (``$ `` prompts): each line is a command. ``make TARGET``
  is checked with ``make -n TARGET`` from the repository's root (it would set up a machine);
  ``pip install SPEC`` is checked against pyproject.toml (the extras must exist; installing is not a
  test's business); every other line runs for real in the page's folder, ``python`` being this
  interpreter, so docs commands are written with small arguments;
- ``c``, ``cpp`` with ``file=NAME``: written to NAME in the page's folder before the commands that
  compile them run;
- ``cmake``: every ``aofc_*`` function it calls must be defined in ``cmake/``;
- ``text``, ``toml``, ``json``: output or data, never run.

Every command shown runs: a run of minutes is shown with small arguments and a site's address with a
local stand-in, the full form named in the prose; the fast tests fail on a fence without a known
language and on a ``no-run`` fence. Running the pages
takes minutes (a C compile, a few short studies), so it is marked slow: ``make test`` runs it,
``make check`` runs only the fast structural tests (the fences, ``make -n``, the extras, links and
anchors, the front page's length, no history in the pages).
"""
from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:                              # Python 3.10: the backport the campaign extra brings
    tomllib = pytest.importorskip("tomli")

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RUN_LANGS = {"python", "bash", "sh", "shell", "console"}
FILE_LANGS = {"c", "cpp"}
DATA_LANGS = {"text", "toml", "json"}
KNOWN = RUN_LANGS | FILE_LANGS | DATA_LANGS | {"cmake"}
README_MAX_LINES = 200
PAGE_TIMEOUT_S = 900   # the longest page runs a study of about a minute and compiles C twice

FENCE = re.compile(r"^( {0,3})(```+)(.*)$")
ATTR = re.compile(r'(\w[\w-]*)(?:=("[^"]*"|\S+))?')


@dataclass
class Block:
    page: Path
    line: int                     # 1-based line of the opening fence
    lang: str
    attrs: dict[str, str] = field(default_factory=dict)
    text: str = ""

    @property
    def where(self) -> str:
        page = self.page.relative_to(ROOT) if self.page.is_relative_to(ROOT) else self.page.name
        return f"{page}:{self.line}"

    @property
    def no_run(self) -> bool:
        return "no-run" in self.attrs


def parse(page: Path) -> list[Block]:
    """The fenced blocks of a page, in order; an unclosed fence is an error."""
    blocks: list[Block] = []
    cur: Block | None = None
    body: list[str] = []
    ticks = ""
    for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        m = FENCE.match(line)
        if cur is None and m:
            ticks, info = m.group(2), m.group(3).strip()
            lang, _, rest = info.partition(" ")
            attrs = {k: (v or "").strip('"') for k, v in ATTR.findall(rest)}
            cur, body = Block(page, n, lang, attrs), []
        elif cur is not None and m and m.group(2) == ticks and not m.group(3).strip():
            cur.text = "\n".join(body) + "\n"
            blocks.append(cur)
            cur = None
        elif cur is not None:
            body.append(line)
    if cur is not None:
        raise AssertionError(f"{cur.where}: fence never closed")
    return blocks


def commands(block: Block) -> list[str]:
    """The shell commands of a block: continuation lines joined, prompts stripped, output dropped."""
    out: list[str] = []
    pending = ""
    for raw in block.text.splitlines():
        line = raw
        if block.lang == "console":
            if not line.startswith("$ ") and not pending:
                continue                                  # output shown after a prompt
            line = line[2:] if line.startswith("$ ") else line
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        line, pending = pending + line, ""
        if line.strip() and not line.strip().startswith("#"):
            out.append(line.strip())
    return out


def _words(cmd: str) -> list[str]:
    """The command's words before a comment (shlex drops ``# ...`` with comments=True)."""
    return shlex.split(cmd, comments=True)


def is_make(cmd: str) -> bool:
    w = _words(cmd)
    return bool(w) and w[0] == "make"


def is_pip(cmd: str) -> bool:
    w = _words(cmd)
    return len(w) >= 2 and (w[:2] == ["pip", "install"] or w[:4] == ["python", "-m", "pip", "install"])


ALL_BLOCKS = [b for p in PAGES for b in parse(p)]


def _ids(pages):
    return [str(p.relative_to(ROOT)) for p in pages]


# ---- fast: structure -------------------------------------------------------------------------

def test_every_fence_is_known_and_every_command_runs():
    bad = [f"{b.where}: fence language {b.lang!r} (one of {sorted(KNOWN)})" for b in ALL_BLOCKS
           if b.lang not in KNOWN]
    # Every command a page shows runs in make test: a run too long or an address of one site is
    # shown with small arguments or a local stand-in, and the full form is named in the prose.
    bad += [f"{b.where}: no-run block ({b.attrs.get('reason', 'no reason')}): show a runnable form"
            for b in ALL_BLOCKS if b.no_run]
    bad += [f"{b.where}: a {b.lang} block needs file=NAME" for b in ALL_BLOCKS
            if b.lang in FILE_LANGS and not b.attrs.get("file")]
    assert not bad, "\n".join(bad)
    runnable = [b for b in ALL_BLOCKS if b.lang in RUN_LANGS]
    print(f"\ndocs: {len(runnable)} runnable blocks")
    assert len(runnable) >= len(PAGES), "most pages show a command"


def test_make_lines_resolve():
    cmds = sorted({c for b in ALL_BLOCKS if b.lang in RUN_LANGS and not b.no_run
                   for c in commands(b) if is_make(c)})
    assert any(_words(c)[1:2] == ["demo"] for c in cmds) and any(_words(c)[1:2] == ["test"] for c in cmds)
    for c in cmds:
        r = subprocess.run(["make", "-n", *_words(c)[1:]], cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, f"make -n {' '.join(_words(c)[1:])}: {r.stderr.strip()[-500:]}"


def test_pip_lines_name_real_extras():
    extras = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])
    cmds = [(b, c) for b in ALL_BLOCKS if b.lang in RUN_LANGS for c in commands(b) if is_pip(c)]
    assert cmds
    for b, c in cmds:
        specs = [w for w in _words(c)[2:] if not w.startswith("-")]
        assert specs, f"{b.where}: {c}"
        for spec in specs:
            m = re.fullmatch(r"(\.|aofc_rt)(?:\[([\w,-]+)\])?", spec)
            assert m, f"{b.where}: {spec!r}: install the project as '.[EXTRAS]' from the clone"
            unknown = set((m.group(2) or "").split(",")) - extras - {""}
            assert not unknown, f"{b.where}: extras {sorted(unknown)} not in pyproject.toml {sorted(extras)}"


def test_cmake_blocks_call_defined_functions():
    defined = set(re.findall(r"^\s*function\((\w+)", "".join(
        p.read_text() for p in (ROOT / "cmake").glob("*.cmake")), re.M))
    assert (ROOT / "cmake" / "aofcConfig.cmake.in").is_file()     # find_package(aofc)
    for b in (b for b in ALL_BLOCKS if b.lang == "cmake"):
        called = set(re.findall(r"\b(aofc_\w+)\s*\(", b.text))
        assert called <= defined, f"{b.where}: {sorted(called - defined)} not defined in cmake/"


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    s = re.sub(r"[`*_]", "", heading.strip().lower())
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = re.sub(r"^```.*?^```", "", page.read_text(encoding="utf-8"), flags=re.S | re.M)
    return {_slug(m) for m in re.findall(r"^#{1,6}\s+(.*)$", text, re.M)}


LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=_ids(PAGES))
def test_links_and_anchors_resolve(page):
    text = re.sub(r"^```.*?^```", "", page.read_text(encoding="utf-8"), flags=re.S | re.M)
    bad = []
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target):
            continue                                            # an external address
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            bad.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            bad.append(f"{target}: no heading #{anchor} in {dest.relative_to(ROOT)}")
    assert not bad, f"{page.relative_to(ROOT)}:\n" + "\n".join(bad)


HISTORY = [
    (re.compile(r"\bissues? #?\d+", re.I), "an issue number"),
    (re.compile(r"\b20\d\d-\d\d-\d\d\b"), "a date"),
    (re.compile(r"\bcommit [0-9a-f]{7,}\b"), "a commit hash"),
    (re.compile(r"\b(?:first|second) part\b", re.I), "the project's history"),
    (re.compile(r"\bload average\b", re.I), "a machine's load"),
]


@pytest.mark.parametrize("page", PAGES, ids=_ids(PAGES))
def test_pages_hold_no_history(page):
    # History belongs in CHANGELOG.md: a page says what is, and stays true when read later.
    text = page.read_text(encoding="utf-8")
    bad = [f"line {text[:m.start()].count(chr(10)) + 1}: {what}: {m.group(0)!r}"
           for rx, what in HISTORY for m in rx.finditer(text)]
    assert not bad, f"{page.relative_to(ROOT)}:\n" + "\n".join(bad)


def test_readme_is_a_front_page():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md: {len(lines)} lines; details go to docs/"


# ---- the runner ------------------------------------------------------------------------------

def _env(folder: Path) -> dict[str, str]:
    """The environment of a page's commands: ``python`` is this interpreter, aofc_rt as imported here."""
    bin_dir = folder / ".bin"
    bin_dir.mkdir(exist_ok=True)
    shim = bin_dir / "python"
    if not shim.exists():
        # A script, not a symlink: a venv's interpreter finds its site-packages only through its own path.
        shim.write_text(f'#!/bin/sh\nexec {shlex.quote(sys.executable)} "$@"\n')
        shim.chmod(0o755)
    env = dict(os.environ)
    env["PATH"] = f"{bin_dir}{os.pathsep}{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    import aofc_rt
    pkg_parent = str(Path(aofc_rt.__file__).resolve().parent.parent)
    if os.path.islink(Path(aofc_rt.__file__).parent / "__init__.py") or "PYTHONPATH" in env:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (env.get("PYTHONPATH"), pkg_parent) if p)
    env["MPLBACKEND"] = "Agg"
    return env


def run_page(blocks: list[Block], folder: Path) -> None:
    """Runs a page's blocks in order in ``folder``; raises AssertionError naming the failing block."""
    env = _env(folder)
    # Commands name the repository's example inputs as a clone has them (examples/campaigns/r50.toml).
    if not (folder / "examples").exists():
        (folder / "examples").symlink_to(ROOT / "examples")
    namespace: dict = {"__name__": "__docs__"}
    old = Path.cwd()
    os.chdir(folder)
    try:
        # Source files first: the prose may show the compile line before the file it compiles.
        for b in blocks:
            if b.lang in FILE_LANGS and not b.no_run:
                (folder / b.attrs["file"]).write_text(b.text)
        for b in blocks:
            if b.no_run or b.lang in FILE_LANGS:
                continue
            if b.lang == "python":
                try:
                    exec(compile(b.text, b.where, "exec"), namespace)   # noqa: S102 - the docs' own code
                except Exception as exc:
                    raise AssertionError(f"{b.where}: python block failed: {exc!r}") from exc
            elif b.lang in RUN_LANGS:
                script = [c for c in commands(b) if not is_make(c) and not is_pip(c)]
                if not script:
                    continue
                r = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", "\n".join(script)], cwd=folder,
                                   env=env, capture_output=True, text=True, timeout=PAGE_TIMEOUT_S)
                assert r.returncode == 0, (f"{b.where}: exit {r.returncode}\n$ " + "\n$ ".join(script)
                                           + f"\n{r.stdout[-1500:]}\n{r.stderr[-3000:]}")
    finally:
        os.chdir(old)


def test_the_runner_fails_on_a_broken_command(tmp_path):
    page = tmp_path / "broken.md"
    page.write_text("```bash\npython -c \"print('ok')\"\npython -m aofc_rt_no_such_module --help\n```\n"
                    "```python\nraise SystemExit('never reached')\n```\n")
    blocks = parse(page)
    with pytest.raises(AssertionError, match="broken.md:1: exit"):
        run_page(blocks, tmp_path)
    page.write_text("```python\nx = 1\n```\n```python\nassert x == 2, 'x is one'\n```\n")
    with pytest.raises(AssertionError, match="broken.md:4: python block failed"):
        run_page(parse(page), tmp_path)


# ---- slow: every page's commands, for real ---------------------------------------------------

RUNNABLE = [p for p in PAGES if any(b.lang in RUN_LANGS and not b.no_run for b in parse(p))]


@pytest.mark.slow
@pytest.mark.skipif(bool(os.environ.get("AOFC_EXPECT_CORE")),
                    reason="the memory-checking reruns of make test test the module, not the pages: "
                           "the plain pytest run of make test runs every page's commands")
@pytest.mark.parametrize("page", RUNNABLE, ids=_ids(RUNNABLE))
def test_page_commands_run(page, tmp_path):
    run_page(parse(page), tmp_path)
