"""Benchmark of issue 26: the cost per sample against the number of closures (1 to 30).

The robot: a comb of k planar four-bars (``tests/fourbar.py``) side by side on one ground,
each closed by a 3-D point (a redundant row each: rank 2 of 3), each crank actuated; the tree
has 3k revolute joints and the closures 3k rows (wl16 has 30). Per sample of
``noc.inverse_dynamics`` with ``q_guess`` (one sample, tracked from a closed guess) on the
compiled and the Python path, and one ``pin.constraintDynamics`` (StdVec, mu 1e-8) on the
same robot. :func:`scaling_rows` returns the rows for ``benchmarks/run.py``; each compiled
result is compared with the Python one first (1e-10 relative).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

import noc

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

import fourbar  # noqa: E402
from kernel import gap_between, stick_of, use_path  # noqa: E402
from run import timed  # noqa: E402

COUNTS = (1, 2, 5, 10, 20, 30)


def comb(k: int) -> noc.ClosedChain:
    """k four-bars 0.5 m apart along y on one ground, closed by points; cranks actuated."""
    body = fourbar.URDF.split('<link name="ground"/>', 1)[1].rsplit("</robot>", 1)[0]
    loops = []
    for i in range(1, k + 1):
        part = body
        for name in ("l_crank", "l_coupler", "l_rocker", "crank", "knee", "rocker",
                     "tip_coupler", "tip_rocker"):
            part = part.replace(f'"{name}"', f'"{name}_{i}"')
        part = part.replace("loop_1_point", f"loop_{i}_point")
        part = part.replace('<origin xyz="0 0 0"/>', f'<origin xyz="0 {0.5 * i} 0"/>')
        part = part.replace(f'<origin xyz="{fourbar.GROUND} 0 0"/>',
                            f'<origin xyz="{fourbar.GROUND} {0.5 * i} 0"/>')
        loops.append(part)
    urdf = '<?xml version="1.0"?>\n<robot name="comb">\n  <link name="ground"/>' + \
        "".join(loops) + "</robot>\n"
    model = pin.buildModelFromXML(urdf)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    chain = noc.ClosedChain(model, noc.find_closures(model),
                            [f"crank_{i}" for i in range(1, k + 1)])
    one = fourbar.guess(0.30)
    guess = np.zeros(model.nq)
    for i in range(1, k + 1):
        for j, name in enumerate(("crank", "knee", "rocker")):
            guess[model.joints[model.getJointId(f"{name}_{i}")].idx_q] = one[j]
    chain.q_reference = chain.complete(np.full(k, 0.30), guess)
    return chain


def scaling_rows(quick: bool = False) -> list[dict]:
    """Rows per k: seconds per sample and ratios to constraintDynamics on the same robot."""
    reps = 3 if quick else 7
    rows = []
    for k in COUNTS:
        chain = comb(k)
        qa = np.full(k, 0.31)
        dqa, ddqa = np.linspace(1.0, 2.0, k), np.linspace(-3.0, 3.0, k)
        guess = chain.q_reference
        number = max(20, 2000 // k)
        stick, _ = stick_of(chain, qa, dqa, ddqa, reps, number, mu=1e-8, q_guess=guess)
        out = {}
        for path in ("compiled", "python"):
            use_path(path)

            def fn(chain=chain, qa=qa, dqa=dqa, ddqa=ddqa, guess=guess):
                return noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=guess)
            out[path] = fn()
            n = number if path == "compiled" else max(5, number // 20)
            timing = timed(fn, number=n, repeat=reps)
            t = timing["median"]
            rows.append({**timing,
                         "name": f"scaling: comb of {k} four-bars ({3 * k} joints, {3 * k} "
                                 f"closure rows), noc.inverse_dynamics with q_guess, {path}",
                         "group": "scaling", "per": "sample", "path": path, "k": k,
                         "nv": chain.nv, "ratio_same_chain": t / stick,
                         "constraintDynamics_s": stick})
        gap_between(out["python"], out["compiled"], f"comb of {k}: the paths differ")
    use_path("auto")
    return rows


if __name__ == "__main__":
    for r in scaling_rows(quick="--quick" in sys.argv):
        print(f"k={r['k']:2d} nv={r['nv']:3d} {r['path']:8s} {r['median'] * 1e6:10.1f} us "
              f"{r['ratio_same_chain']:8.2f} x cD ({r['constraintDynamics_s'] * 1e6:.1f} us)")
