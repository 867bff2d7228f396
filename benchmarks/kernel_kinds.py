"""Benchmark of issue 26 (kinds): the closure kinds on the compiled kernel.

Run from the repository's top folder, where the kernel is built: ``python
benchmarks/kernel_kinds.py`` (``--quick`` for fewer repeats). The spatial arm of
``tests/noc/published/test_closure_kinds.py`` (six revolutes closed on the ground through a
revolute or a universal closure): ``noc.inverse_dynamics`` of one sample from qa and of a
motion of 1000 samples (per sample), with ``NOC_KERNEL=compiled`` and ``=python``, as ratios
to one ``pinocchio.constraintDynamics`` call made the fastest way (``benchmarks/run.py``'s
yardstick) on the arm's twin: the same mechanism with the closing joint in the tree and the
loop closed by a weld, the form Pinocchio itself computes (it has no revolute or universal
closure). Medians in this process. Each compiled result is first compared with the Python
one (1e-10 relative). Not part of the test suite; it prints its rows and writes nothing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import noc

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "tests" / "noc" / "published"))  # the arm and its twin

import test_closure_kinds as arm  # noqa: E402
from _files import smooth_motion  # noqa: E402
from kernel import both_paths, per_sample, use_path, yardstick_of  # noqa: E402
from run import machine, timed  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args(argv)
    reps, number = (3, 200) if args.quick else (7, 1000)
    print(machine())
    for kind in ("revolute", "universal"):
        chain, twin = arm.closure_form(kind), arm.twin(kind)
        qa, dqa, ddqa = smooth_motion(np.zeros(len(arm.KINDS[kind])), n=1000,
                                      amplitude=arm.AMPLITUDE)
        call, _ = yardstick_of(twin, qa[500], dqa[500], ddqa[500])
        sample = (qa[500], dqa[500], ddqa[500])
        for label, args_, n in (("one sample", sample, 1),
                                ("motion of 1000, per sample", (qa, dqa, ddqa), len(qa))):
            def fn(a=args_, c=chain):
                return noc.inverse_dynamics(c, *a)

            gap = both_paths(fn)
            for path in ("compiled", "python"):
                use_path(path)
                # the yardstick timed right before each row: the machine's load drifts
                stick = timed(call, number=2000, repeat=reps)["median"]
                per = per_sample(fn, n, reps, number)
                print(f"  {kind:9s} {label:28s} {path:8s} {per * 1e6:9.2f} us  "
                      f"{per / stick:7.2f}x  (constraintDynamics {stick * 1e6:.2f} us on "
                      f"the twin; paths differ by {gap:.1e})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
