"""Checkpoints through files between Python and a C++ flight program, bit for bit.

Python (the reference) flies, writes its checkpoint; the C++ program restores it, steps recorded
samples and writes its commands and checkpoint; Python restores that one into both implementations
and every command and state equals the reference that flew on without any file.
    python checkpoint_files.py CHECKPOINT_REPLAY WORKDIR
"""
import pathlib
import subprocess
import sys

import numpy as np

from aofc_rt import Controller, checkpoint, r50
from aofc_rt.reference import Controller as ReferenceController


def bits(x):
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.uint64)


def main(tool: str, work: str) -> int:
    out = pathlib.Path(work)
    out.mkdir(parents=True, exist_ok=True)
    design = r50.paper_design()
    design.save_text(out / "r50.design")
    rng = np.random.default_rng(7)
    ref = ReferenceController(design)
    for k in range(300):
        ref.step(0.1 * np.sign(np.sin(0.02 * k)), rng.normal(0, 0.03), [rng.normal(0, 0.2)])
    checkpoint.save_text(ref.state(), design, out / "python.ckpt")
    samples = [(float(0.12 * np.sign(np.sin(0.03 * k))), float(rng.normal(0, 0.03)), float(rng.normal(0, 0.2)))
               for k in range(400)]
    samples[123] = (samples[123][0], float("nan"), samples[123][2])  # a rejected sample on the way
    (out / "samples.txt").write_text("".join(f"{a!r} {b!r} {c!r}\n" for a, b, c in samples))
    subprocess.run([tool, str(out / "r50.design"), str(out / "python.ckpt"), str(out / "samples.txt"),
                    str(out / "commands.txt"), str(out / "cpp.ckpt")], check=True)
    expected = [(ref.step(a, b, [c]), ref.telemetry()["status"]) for a, b, c in samples]
    got = [line.split() for line in (out / "commands.txt").read_text().splitlines()]
    failures = 0
    if len(got) != len(expected):
        print(f"{len(got)} commands from C++, expected {len(expected)}")
        return 1
    for k, ((u, st), (u_cpp, st_cpp)) in enumerate(zip(expected, got)):
        if np.any(bits(u) != bits(float(u_cpp))) or st != int(st_cpp):
            failures += 1
            if failures < 5:
                print(f"sample {k}: C++ {u_cpp} {st_cpp}, Python {u!r} {st}")
    header, cpp_state = checkpoint.load_text(out / "cpp.ckpt", design)
    ref_state = ref.state()
    for key in ref_state:
        if not np.array_equal(bits(ref_state[key]), bits(cpp_state[key])):
            failures += 1
            print(f"C++ checkpoint {key} differs from the reference's")
    # The C++ checkpoint restores into both implementations, which go on as the reference does.
    restored = [cls(design) for cls in (Controller, ReferenceController)]
    for c in restored:
        c.set_state(cpp_state)
    for k in range(100):
        args = (0.05, float(0.01 * np.sin(0.1 * k)), [0.0])
        u = ref.step(*args)
        failures += sum(int(np.any(bits(c.step(*args)) != bits(u))) for c in restored)
    final = ref.state()
    for c in restored:
        failures += sum(not np.array_equal(bits(final[k]), bits(c.state()[k])) for k in final)
    print(f"checkpoint files: {len(samples)} samples through a Python and a C++ checkpoint, "
          f"header {header}, {failures} differences")
    print(f"{1 if failures == 0 else 0} passed, {0 if failures == 0 else 1} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
