"""Benchmarks of issue 26: the compiled kernel noc._kernel, on both paths.

``benchmarks/run.py`` calls :func:`kernel_rows` and :func:`kernel_targets`; run alone
(``python benchmarks/kernel.py``, ``--quick`` for fewer repeats) it prints these rows only and
writes ``benchmarks/kernel_results.json``. As in ``run.py``, every row is a median over
repeated timings in this process, as a ratio to one ``pinocchio.constraintDynamics`` call on
the same chain made the fastest way (``run.yardstick``: preallocated data, StdVec
containers, one proximal iteration): ``ratio_same_chain``.

Rows: ``noc.inverse_dynamics`` (``method="fast"``) with ``NOC_KERNEL=compiled`` and
``=python`` on the 3-PSP's three cuts (one sample from qa: the aggressive motion's sample 37;
a batch of its first 1000 samples, per sample) and on the five-bar of ``robots/fivebar``
with ``q_guess`` (one sample; a motion of 1000, per sample); the scaling with 1 to 30
closures (``benchmarks/kernel_scaling.py``); and the rows of the other parts of the issue,
from each ``benchmarks/kernel_<part>.py`` that is present and has a function named
``<something>_rows(quick)`` (forward dynamics, the joint-space model, ``method="noc"``, the
regressor). Each compiled result is compared with the Python one before it is timed (1e-10
relative). Asserts nothing else.

The helpers every ``benchmarks/kernel_<part>.py`` shares are here: :func:`use_path`,
:func:`both_paths` and :func:`gap_between` (the comparison of both paths), :func:`yardstick_of`
and :func:`stick_of` (the yardstick at one sample's state), :func:`per_sample`, and
:func:`fivebar` (the five-bar's sample and motion).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
from collections.abc import Callable, MutableMapping
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from run import machine, print_rows, timed, yardstick  # noqa: E402

import noc  # noqa: E402
from noc.compiled import reset_path  # noqa: E402
from psp3_pin import Psp3  # noqa: E402
from psp3_pin.trajectories import aggressive  # noqa: E402

#: the other parts' benchmark modules (each optional here: the lead merges them)
PARTS = ("kernel_forward", "kernel_noc", "kernel_regressor", "kernel_hybrid", "kernel_kinds")


def use_path(path: str) -> None:
    """Set NOC_KERNEL in this process (noc reads it once: reset_path)."""
    os.environ["NOC_KERNEL"] = path
    reset_path()


def _flat(result: object) -> np.ndarray:
    """A result as one vector (a JointSpaceModel: its I, C and tau_g)."""
    if isinstance(result, noc.JointSpaceModel):
        return np.concatenate([np.ravel(x) for x in (result.I, result.C, result.tau_g)])
    return np.ravel(result)


def gap_between(py: object, cc: object,
                what: str = "the compiled path differs from the Python path") -> float:
    """max |cc - py| / max |py|; above 1e-10 it stops the benchmark (``what`` by how much)."""
    py, cc = _flat(py), _flat(cc)
    gap = float(np.abs(py - cc).max() / max(np.abs(py).max(), 1e-300))
    if not gap <= 1e-10:
        raise SystemExit(f"{what} by {gap:.2e}")
    return gap


def both_paths(fn: Callable[[], object]) -> float:
    """fn() under NOC_KERNEL=python and =compiled; the results must agree to 1e-10 (the gap)."""
    use_path("python")
    py = fn()
    use_path("compiled")
    return gap_between(py, fn())


def yardstick_of(chain: noc.ClosedChain, qa, dqa, ddqa, mu: float = 0.0, **kw) -> tuple:
    """``run.yardstick``'s call (one constraintDynamics the fastest way) at one sample's
    closed state and forces by the Python path (``kw``: q_guess), and that sample's
    ``noc.inverse_dynamics_result``."""
    use_path("python")
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, **kw)
    call, _, _ = yardstick(chain, res.q, res.dq, res.tau_a, mu=mu)
    return call, res


def stick_of(chain: noc.ClosedChain, qa, dqa, ddqa, reps: int, number: int = 2000,
             mu: float = 0.0, **kw) -> tuple:
    """The yardstick (:func:`yardstick_of`) timed: its median seconds, and the sample's result."""
    call, res = yardstick_of(chain, qa, dqa, ddqa, mu, **kw)
    return timed(call, number=number, repeat=reps)["median"], res


def per_sample(fn: Callable[[], object], n: int, reps: int, number: int) -> float:
    """Median seconds per sample of fn(), a call on n samples, timed ``number // n`` times."""
    return timed(fn, number=max(1, number // n), repeat=reps)["median"] / n


def fivebar(n: int) -> tuple:
    """The five-bar of ``robots/fivebar`` (URDF + YAML), one sample about its reference
    (qa, dqa, ddqa) and a smooth motion of n samples: (chain, sample, motion)."""
    five = ROOT / "robots" / "fivebar"
    fb = noc.chain_from_urdf(str(five / "fivebar.urdf"), closures=str(five / "fivebar.yaml"))
    qa0 = fb.qa_of(fb.q_reference)
    one = (qa0 + 0.05, np.array([0.3, -0.2]), np.array([1.5, 0.7]))
    t = np.linspace(0.0, 1.0, n)[:, None]
    many = (qa0 + 0.05 * np.sin(t * [1.0, 2.0]), 0.05 * np.cos(t * [1.0, 2.0]) * [1.0, 2.0],
            -0.05 * np.sin(t * [1.0, 2.0]) * [1.0, 4.0])
    return fb, one, many


def _rows_for(name, chain, one, batch, stick, reps, number) -> list[dict]:
    """Rows of one chain: one sample and a batch, per path, per sample."""
    out = []
    n_batch = len(batch[0])
    for label, fn, n in (("one sample", one, 1), (f"batch of {n_batch}, per sample",
                                                   lambda: noc.inverse_dynamics(chain, *batch[0:3],
                                                                                **batch[3]),
                                                   n_batch)):
        gap = both_paths(fn)
        for path in ("compiled", "python"):
            use_path(path)
            calls = max(1, number // n) if path == "compiled" else max(1, number // (10 * n))
            t = timed(fn, number=calls, repeat=reps)
            per = {k: (v / n if k != "runs" else v) for k, v in t.items()}
            out.append({"name": f"noc.inverse_dynamics, {name}, {label}, {path}",
                        "group": "kernel", "per": "sample", "path": path, **per,
                        "ratio_same_chain": per["median"] / stick, "gap_to_python": gap})
    return out


def inverse_rows(quick: bool = False) -> list[dict]:
    """The inverse-dynamics rows of the 3-PSP's cuts and the five-bar, both paths."""
    reps, number = (3, 300) if quick else (7, 2000)
    rows = []
    traj = aggressive().sample(1001)
    a, da, dda = traj.a[37].copy(), traj.da[37].copy(), traj.dda[37].copy()
    robot = Psp3()
    for cut in ("spherical", "platform", "floating"):
        chain = robot.chain(cut)
        stick, _ = stick_of(chain, a, da, dda, reps, number)
        batch = (traj.a[:1000], traj.da[:1000], traj.dda[:1000], {})
        rows += _rows_for(f"3-PSP {cut} cut", chain,
                          lambda c=chain: noc.inverse_dynamics(c, a, da, dda), batch, stick,
                          reps, number)
    fb, (qa, dqa, ddqa), motion = fivebar(1000)
    fstick, fres = stick_of(fb, qa, dqa, ddqa, reps, number, mu=1e-12)
    guess = fres.q
    fbatch = (*motion, {"q_guess": guess})
    rows += _rows_for("five-bar with q_guess", fb,
                      lambda: noc.inverse_dynamics(fb, qa, dqa, ddqa, q_guess=guess),
                      fbatch, fstick, reps, number)
    use_path("auto")
    return rows


class _RereadEnviron(MutableMapping):
    """os.environ, with NOC_KERNEL read again by noc after each change (reset_path)."""

    def __init__(self, real):
        self.real = real

    def __getitem__(self, key):
        return self.real[key]

    def __setitem__(self, key, value):
        self.real[key] = value
        reset_path()

    def __delitem__(self, key):
        del self.real[key]
        reset_path()

    def __iter__(self):
        return iter(self.real)

    def __len__(self):
        return len(self.real)


def kernel_rows(quick: bool = False) -> list[dict]:
    """Every row of issue 26: inverse dynamics, the scaling, and the other parts' rows."""
    from kernel_scaling import scaling_rows

    rows = inverse_rows(quick) + scaling_rows(quick)
    for part in PARTS:
        try:
            module = importlib.import_module(part)
        except ModuleNotFoundError:
            continue  # that part is not merged on this branch
        real = os.environ
        # a part may set NOC_KERNEL through os.environ: each change is seen (the same mapping)
        os.environ = _RereadEnviron(real)  # noqa: B003
        try:
            for name in dir(module):
                if (name.endswith("_rows") and not name.startswith("_")
                        and callable(getattr(module, name))):
                    for r in getattr(module, name)(quick):
                        # a part's rows give seconds per sample and the ratio to its own
                        # chain's constraintDynamics call
                        r.setdefault("median", r.get("per_sample_s"))
                        r.setdefault("q25", r["median"])  # a part gives the median only
                        r.setdefault("q75", r["median"])
                        r.setdefault("group", part)
                        if "ratio_to_constraintDynamics" in r:
                            r.setdefault("ratio_same_chain", r["ratio_to_constraintDynamics"])
                        rows.append(r)
        finally:
            os.environ = real  # noqa: B003
            use_path("auto")
    return rows


def kernel_targets(rows: list[dict]) -> dict[str, float]:
    """The targets of issue 26 that these rows measure, by name: the measured ratio."""
    def ratio(prefix: str) -> float:
        return next(r for r in rows if r["name"].startswith(prefix))["ratio_same_chain"]

    out = {}
    for cut in ("spherical", "platform", "floating"):
        out[f"issue 26: noc.inverse_dynamics, 3-PSP {cut} cut, one sample, compiled <= 1.5 x"] = \
            ratio(f"noc.inverse_dynamics, 3-PSP {cut} cut, one sample, compiled")
        out[f"issue 26: batch per sample, 3-PSP {cut} cut, compiled <= 0.5 x"] = \
            ratio(f"noc.inverse_dynamics, 3-PSP {cut} cut, batch of 1000, per sample, compiled")
    out["issue 26: noc.inverse_dynamics, five-bar with q_guess, one sample, compiled <= 2 x"] = \
        ratio("noc.inverse_dynamics, five-bar with q_guess, one sample, compiled")
    out["issue 26: five-bar motion per sample, compiled <= 0.5 x"] = \
        ratio("noc.inverse_dynamics, five-bar with q_guess, batch of 1000, per sample, compiled")
    scaling = [r for r in rows if r.get("group") == "scaling" and r["path"] == "compiled"]
    if len(scaling) >= 2:
        first, last = scaling[0], scaling[-1]
        out[f"issue 26: scaling, compiled seconds per sample at k={last['k']} / k="
            f"{first['k']} (the tree {last['nv'] // first['nv']} x larger)"] = \
            last["median"] / first["median"]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "kernel_results.json"))
    args = parser.parse_args(argv)
    from noc.compiled import loaded_kernel

    use_path("compiled")
    loaded_kernel()  # KernelUnavailable names the cause if it is not built
    rows = kernel_rows(args.quick)
    for r in rows:
        r.setdefault("ratio_to_constraintDynamics", r["ratio_same_chain"])
    print_rows(rows, width=96)
    targets = kernel_targets(rows)
    for k, v in targets.items():
        print(f"  {k}: {v:.3g}")
    Path(args.output).write_text(json.dumps({"machine": machine(), "rows": rows,
                                             "targets": targets,
                                             "load_average": list(os.getloadavg())},
                                            indent=1) + "\n")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
