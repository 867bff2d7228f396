"""Benchmark of issue 26 (method noc, the regressor, the threads) on the compiled kernel.

Run from the repository's top folder with the kernel built: ``python benchmarks/kernel_noc.py``
(``--quick`` for fewer repeats). As in ``benchmarks/run.py``, each row is a median over
repeated timings in this process, as a ratio to one ``pinocchio.constraintDynamics`` call on
the same chain made the fastest way (``run.yardstick``: preallocated data, StdVec
containers). Every compiled result is first compared with the Python one (1e-10 relative).

Rows: ``noc.inverse_dynamics(..., method="noc")`` on the 3-PSP's spherical cut (one sample from
qa, a batch of 1000) and on the five-bar with ``q_guess`` (one sample), each next to
``method="fast"``; ``noc.regressor`` with
friction columns on 10^4 samples of the 3-PSP (closed form) and of the five-bar (a motion from
``q_guess``), compiled and Python ("today"); the 3-PSP batches on 1 and 2 threads
(``NOC_KERNEL_THREADS``). Not part of the test suite. Writes ``--output``
(default ``benchmarks/kernel_noc_results.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import noc

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from kernel import both_paths, fivebar, per_sample, stick_of, use_path  # noqa: E402
from run import machine  # noqa: E402

from psp3_pin import Psp3  # noqa: E402
from psp3_pin.trajectories import aggressive  # noqa: E402


def row(rows, name, fn, n, stick, reps, number, path="compiled", threads="1"):
    os.environ["NOC_KERNEL_THREADS"] = threads
    use_path(path)
    per = per_sample(fn, n, reps, number)
    rows.append({"name": name, "path": path, "threads": int(threads), "per_sample_s": per,
                 "ratio_to_constraintDynamics": per / stick})
    return per


def _case_rows(rows, cases, stick, reps, number, quick, big, threaded):
    """Each case (name, fn, n samples) on both paths (Python skipped for ``big`` when
    ``quick``), and on 2 threads where ``threaded`` and n > 1; each compared first."""
    for name, fn, n in cases:
        both_paths(fn)
        for path in ("compiled", "python"):
            if path == "python" and n == big and quick:
                continue
            row(rows, f"{name}, {path}", fn, n, stick, 1 if n == big else reps,
                n if n == big else number, path)
        if threaded and n > 1:
            row(rows, f"{name}, compiled, 2 threads", fn, n, stick,
                1 if n == big else reps, n if n == big else number, threads="2")


def noc_rows(quick: bool = False) -> list[dict]:
    """The rows: per-sample seconds and ratios to one constraintDynamics call on the chain."""
    reps, number = (3, 200) if quick else (7, 1000)
    big = 10_000
    from noc.compiled import loaded_kernel

    use_path("compiled")
    loaded_kernel()  # KernelUnavailable names the cause if it is not built
    rows: list[dict] = []
    traj = aggressive().sample(big + 1)
    psp = Psp3().chain("spherical")
    one = tuple(x[37].copy() for x in (traj.a, traj.da, traj.dda))
    stick, _ = stick_of(psp, *one, reps)
    rows.append({"name": "pin.constraintDynamics, 3-PSP spherical cut", "path": "yardstick",
                 "per_sample_s": stick, "ratio_to_constraintDynamics": 1.0})
    batch = (traj.a[:1000], traj.da[:1000], traj.dda[:1000])
    many = (traj.a[:big], traj.da[:big], traj.dda[:big])
    cases = [
        ("noc method, 3-PSP spherical, one sample",
         lambda: noc.inverse_dynamics(psp, *one, method="noc"), 1),
        ("fast method, 3-PSP spherical, one sample",
         lambda: noc.inverse_dynamics(psp, *one), 1),
        ("noc method, 3-PSP spherical, batch of 1000",
         lambda: noc.inverse_dynamics(psp, *batch, method="noc"), 1000),
        ("fast method, 3-PSP spherical, batch of 1000",
         lambda: noc.inverse_dynamics(psp, *batch), 1000),
        (f"regressor + friction, 3-PSP spherical, {big} samples",
         lambda: noc.regressor(psp, *many, friction=True), big),
    ]
    _case_rows(rows, cases, stick, reps, number, quick, big, threaded=True)

    fb, fone, fmany = fivebar(big)
    fstick, fres = stick_of(fb, *fone, reps, mu=1e-12)
    guess = fres.q
    rows.append({"name": "pin.constraintDynamics, five-bar", "path": "yardstick",
                 "per_sample_s": fstick, "ratio_to_constraintDynamics": 1.0})
    cases = [
        ("noc method, five-bar with q_guess, one sample",
         lambda: noc.inverse_dynamics(fb, *fone, method="noc", q_guess=guess), 1),
        ("fast method, five-bar with q_guess, one sample",
         lambda: noc.inverse_dynamics(fb, *fone, q_guess=guess), 1),
        (f"regressor + friction, five-bar with q_guess, {big} samples",
         lambda: noc.regressor(fb, *fmany, friction=True, q_guess=guess), big),
    ]
    _case_rows(rows, cases, fstick, reps, number, quick, big, threaded=False)
    os.environ["NOC_KERNEL_THREADS"] = "1"
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--output",
                        default=str(ROOT / "benchmarks" / "kernel_noc_results.json"))
    args = parser.parse_args(argv)
    rows = noc_rows(args.quick)
    print(f"{'row':<78} {'us/sample':>10} {'x cD':>8}")
    for r in rows:
        print(f"{r['name']:<78} {r['per_sample_s'] * 1e6:10.2f} "
              f"{r['ratio_to_constraintDynamics']:8.3g}")
    Path(args.output).write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1)
                                 + "\n")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
