"""Benchmark of issue 26 (work in progress): the compiled kernel noc._kernel.

Run from the repository's top folder, in an environment where ``pip install .`` built the
kernel: ``python benchmarks/kernel.py`` (``--quick`` for fewer repeats). As in
``benchmarks/run.py``, every row is a median over repeated timings in this process, as a ratio
to one ``pinocchio.constraintDynamics`` call on the same chain made the fastest way
(preallocated data, ``StdVec_RigidConstraintModel`` containers, one proximal iteration).

Rows: ``noc.inverse_dynamics`` (``method="fast"``) on the 3-PSP's spherical cut, one sample
from qa and a batch of 1000 (per sample), with ``NOC_KERNEL=compiled`` and ``NOC_KERNEL=python``
(the same inputs as ``benchmarks/run.py``: the aggressive motion's sample 37, and its 1000
first samples); and the five-bar of ``robots/fivebar`` with ``q_guess``. Each compiled result
is compared with the Python one before it is timed (to 1e-10 relative).

Not part of the test suite: it asserts nothing but the agreement. It writes ``--output``
(default ``benchmarks/kernel_results.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from run import machine, timed, yardstick  # noqa: E402

import noc  # noqa: E402
from noc.compiled import reset_path  # noqa: E402
from psp3_pin import Psp3  # noqa: E402
from psp3_pin.trajectories import aggressive  # noqa: E402


def use_path(path):
    """Set NOC_KERNEL in this process (noc reads it once: reset_path)."""
    os.environ["NOC_KERNEL"] = path
    reset_path()


def both_paths(fn):
    """fn() under NOC_KERNEL=python and =compiled; the results must agree to 1e-10."""
    use_path("python")
    py = fn()
    use_path("compiled")
    cc = fn()
    gap = float(np.abs(py - cc).max() / np.abs(py).max())
    if not gap <= 1e-10:
        raise SystemExit(f"the compiled path differs from the Python path by {gap:.2e}")
    return gap


def rows_for(name, chain, one, batch, stick, reps, number):
    """Rows of one chain: one sample and a batch, per path, as ratios to ``stick``."""
    out = []
    for label, fn, n in (("one sample", one, 1), (f"batch of {len(batch[0])}", None, 0)):
        if fn is None:
            def fn(b=batch):
                return noc.inverse_dynamics(chain, *b)
            n = len(batch[0])
        gap = both_paths(fn)
        for path in ("compiled", "python"):
            use_path(path)
            t = timed(fn, number=max(1, number // n), repeat=reps)
            per = t["median"] / n
            out.append({"name": f"noc.inverse_dynamics, {name}, {label}, {path}",
                        "path": path, "per_sample_s": per,
                        "ratio_to_constraintDynamics": per / stick, "gap_to_python": gap})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "kernel_results.json"))
    args = parser.parse_args(argv)
    reps, number = (3, 200) if args.quick else (9, 1000)
    from noc.compiled import loaded_kernel

    use_path("compiled")
    loaded_kernel()  # KernelUnavailable names the cause if it is not built
    rows = []
    traj = aggressive().sample(1001)
    a, da, dda = traj.a[37].copy(), traj.da[37].copy(), traj.dda[37].copy()
    chain = Psp3().chain("spherical")
    use_path("python")
    res = noc.inverse_dynamics_result(chain, a, da, dda)
    call, _, _ = yardstick(chain, res.q, res.dq, res.tau_a)
    stick = timed(call, number=2000, repeat=reps)["median"]
    rows.append({"name": "pin.constraintDynamics (StdVec, preallocated), spherical cut",
                 "path": "yardstick", "per_sample_s": stick, "ratio_to_constraintDynamics": 1.0})
    batch = (traj.a[:1000], traj.da[:1000], traj.dda[:1000])
    rows += rows_for("3-PSP spherical cut", chain,
                     lambda: noc.inverse_dynamics(chain, a, da, dda), batch, stick, reps, number)

    five = ROOT / "robots" / "fivebar"
    fb = noc.chain_from_urdf(str(five / "fivebar.urdf"), closures=str(five / "fivebar.yaml"))
    qa0 = fb.qa_of(fb.q_reference)
    qa, dqa, ddqa = qa0 + 0.05, np.array([0.3, -0.2]), np.array([1.5, 0.7])
    use_path("python")
    fres = noc.inverse_dynamics_result(fb, qa, dqa, ddqa)
    fcall, _, _ = yardstick(fb, fres.q, fres.dq, fres.tau_a, mu=1e-12)
    fstick = timed(fcall, number=2000, repeat=reps)["median"]
    rows.append({"name": "pin.constraintDynamics (StdVec, preallocated), five-bar",
                 "path": "yardstick", "per_sample_s": fstick,
                 "ratio_to_constraintDynamics": 1.0})
    t = np.linspace(0.0, 1.0, 1000)[:, None]
    fbatch = (qa0 + 0.05 * np.sin(t * [1.0, 2.0]), 0.05 * np.cos(t * [1.0, 2.0]) * [1.0, 2.0],
              -0.05 * np.sin(t * [1.0, 2.0]) * [1.0, 4.0])
    guess = fres.q
    rows += rows_for("five-bar with q_guess", fb,
                     lambda: noc.inverse_dynamics(fb, qa, dqa, ddqa, q_guess=guess),
                     fbatch, fstick, reps, number)
    print(f"{'row':<72} {'us/sample':>10} {'x cD':>8}")
    for r in rows:
        print(f"{r['name']:<72} {r['per_sample_s'] * 1e6:10.2f} "
              f"{r['ratio_to_constraintDynamics']:8.3g}")
    Path(args.output).write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1)
                                 + "\n")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
