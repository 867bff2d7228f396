"""Benchmark of issue 26 (forward): forward dynamics and the joint-space model on the kernel.

Run from the repository's top folder with the kernel built: ``python
benchmarks/kernel_forward.py`` (``--quick`` for fewer repeats). :func:`forward_rows` returns
the rows, for ``benchmarks/run.py`` to call. As there, every row is a median over repeated
timings in this process, as a ratio to one ``pinocchio.constraintDynamics`` call on the same
chain (``run.yardstick``: preallocated data, StdVec containers).

Rows: ``noc.forward_dynamics`` (``method="fast"``) and ``noc.joint_space_model`` on the
3-PSP's spherical cut (closed form; the aggressive motion's sample 37, and its first 1000
samples) and on the five-bar with ``q_guess``, one sample and per sample of a batch of 1000,
with ``NOC_KERNEL=compiled`` and ``=python``. Each compiled result is compared with the Python
one before it is timed (1e-10 relative). Asserts nothing else.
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

from kernel import both_paths, fivebar, per_sample, stick_of, use_path  # noqa: E402


def _chain_rows(name: str, chain: noc.ClosedChain, one: tuple, batch: tuple,
                guess: np.ndarray | None, stick: float, reps: int, number: int) -> list[dict]:
    """(qa, dqa, tau_a) one sample and a batch: forward dynamics and the joint-space model."""
    kw = {} if guess is None else {"q_guess": guess}
    calls = {
        "noc.forward_dynamics": lambda a: noc.forward_dynamics(chain, *a, **kw),
        "noc.joint_space_model": lambda a: noc.joint_space_model(chain, *a[:2], **kw),
    }
    out = []
    for call, f in calls.items():
        for label, args, n in (("one sample", one, 1), (f"batch of {len(batch[0])}", batch,
                                                        len(batch[0]))):
            def fn(f=f, args=args):
                return f(args)
            gap = both_paths(fn)
            for path in ("compiled", "python"):
                use_path(path)
                per = per_sample(fn, n, reps, number)
                out.append({"name": f"{call}, {name}, {label}, {path}", "path": path,
                            "per_sample_s": per, "ratio_to_constraintDynamics": per / stick,
                            "gap_to_python": gap})
    return out


def forward_rows(quick: bool = False) -> list[dict]:
    """The rows: per-sample seconds and ratios to one constraintDynamics call on the chain."""
    from psp3_pin import Psp3
    from psp3_pin.trajectories import aggressive

    reps, number = (3, 200) if quick else (7, 1000)
    use_path("compiled")
    noc.compiled.loaded_kernel()  # KernelUnavailable names the cause if it is not built
    rows = []
    traj = aggressive().sample(1001)
    chain = Psp3().chain("spherical")
    a, da, dda = traj.a[37].copy(), traj.da[37].copy(), traj.dda[37].copy()
    stick, res = stick_of(chain, a, da, dda, reps)
    rows.append({"name": "pin.constraintDynamics (StdVec, preallocated), spherical cut",
                 "path": "yardstick", "per_sample_s": stick, "ratio_to_constraintDynamics": 1.0})
    batch = (traj.a[:1000], traj.da[:1000])
    batch += (noc.inverse_dynamics(chain, *batch, traj.dda[:1000]),)
    rows += _chain_rows("3-PSP spherical cut", chain, (a, da, res.tau_a), batch, None, stick,
                        reps, number)

    fb, (qa, dqa, ddqa), (fqa, fdqa, fddqa) = fivebar(1000)
    fstick, fres = stick_of(fb, qa, dqa, ddqa, reps, mu=1e-12)
    rows.append({"name": "pin.constraintDynamics (StdVec, preallocated), five-bar",
                 "path": "yardstick", "per_sample_s": fstick,
                 "ratio_to_constraintDynamics": 1.0})
    ftau = noc.inverse_dynamics(fb, fqa, fdqa, fddqa, q_guess=fres.q)
    rows += _chain_rows("five-bar with q_guess", fb, (qa, dqa, fres.tau_a),
                        (fqa, fdqa, ftau), fres.q, fstick, reps, number)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args(argv)
    print(f"{'row':<78} {'us/sample':>10} {'x cD':>8}")
    for r in forward_rows(args.quick):
        print(f"{r['name']:<78} {r['per_sample_s'] * 1e6:10.2f} "
              f"{r['ratio_to_constraintDynamics']:8.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
