"""Benchmark of issue 24: the point/weld path unchanged, and the new mechanisms.

Run from the repository's top folder: ``python benchmarks/closure_kinds.py`` (``--quick`` for
fewer repeats). Like ``benchmarks/run.py``, every row is a median over repeated timings in this
process, as a ratio to one ``pinocchio.constraintDynamics`` call made the fastest way
(preallocated data, ``StdVec_RigidConstraintModel`` containers, one proximal iteration): the
3-PSP's spherical cut (``x cD``) and the row's own chain (``x own``).

- *point/weld path*: the rows of ``benchmarks/run.py`` that issue 24 must not slow down, under
  the same names and with the same inputs: ``noc.inverse_dynamics`` on the 3-PSP's three cuts
  (with completion), the four-bar (Newton from the previous sample's q) and the floating rod.
- *mechanisms*: the robots of ``tests/noc/fixtures/mechanisms`` (idle spins, redundant
  actuation, a reference-pose search, MJCF): loading the chain (idle detection runs once per
  chain, not per sample), one sample of ``noc.inverse_dynamics`` near the reference pose, and
  a 20-sample motion per sample. A mechanism that does not load yet is listed with its error.

Not part of the test suite: it asserts nothing. It writes ``--output`` (default
``benchmarks/closure_kinds_results.json``) with the commit of the noc code measured.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # the four-bar and floating-rod test chains
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "tests" / "noc" / "published"))  # the mechanisms' motions

import floatingrod  # noqa: E402
import fourbar  # noqa: E402
from run import machine, print_rows, timed, yardstick  # noqa: E402
from test_mechanisms import motion  # noqa: E402

import noc  # noqa: E402
from psp3_pin import Psp3  # noqa: E402
from psp3_pin.trajectories import aggressive  # noqa: E402

MECHANISMS = ROOT / "tests" / "noc" / "fixtures" / "mechanisms"
#: mechanism -> how it loads (as a user: no options)
LOADERS = {
    "delta": lambda: noc.chain_from_urdf(MECHANISMS / "delta" / "robot.urdf",
                                         closures=MECHANISMS / "delta" / "robot.yaml"),
    "knee": lambda: noc.chain_from_urdf(MECHANISMS / "knee" / "robot.urdf",
                                        closures=MECHANISMS / "knee" / "robot.yaml"),
    "fivebar3": lambda: noc.chain_from_urdf(MECHANISMS / "fivebar3" / "robot.urdf",
                                            closures=MECHANISMS / "fivebar3" / "robot.yaml"),
    "fourbar_open": lambda: noc.chain_from_urdf(
        MECHANISMS / "fourbar_open" / "robot.urdf",
        closures=MECHANISMS / "fourbar_open" / "robot.yaml"),
    "leg_mjcf": lambda: noc.chain_from_mjcf(MECHANISMS / "leg_mjcf" / "leg.xml"),
}


def point_weld_rows(reps: int) -> list[dict]:
    """The rows of benchmarks/run.py on the point/weld path, same names, same inputs."""
    rows = []
    robot = Psp3()
    traj = aggressive().sample(201)
    a, da, dda = traj.a[37].copy(), traj.da[37].copy(), traj.dda[37].copy()
    for cut in ("spherical", "platform", "floating"):
        chain = robot.chain(cut)
        res = noc.inverse_dynamics_result(chain, a, da, dda)
        call, _, _ = yardstick(chain, res.q, res.dq, res.tau_a)
        rows.append({"name": f"pin.constraintDynamics (StdVec, preallocated), {cut} cut",
                     "group": "yardstick", "cut": cut, **timed(call, number=2000, repeat=reps)})
        rows.append({"name": f"noc.inverse_dynamics method=fast, {cut} cut (with completion)",
                     "group": "point/weld", "cut": cut,
                     **timed(lambda chain=chain: noc.inverse_dynamics(chain, a, da, dda),
                             number=300, repeat=reps)})
    m = fourbar.model()
    fb = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    prev = fb.complete(np.array([0.30]), fourbar.guess(0.30))
    rm = floatingrod.model()
    rod = noc.ClosedChain(rm, noc.find_closures(rm), floatingrod.ACTUATED,
                          q_reference=floatingrod.closed_form(rm, np.array([0.4, 0.6])))
    for name, chain, qa, dqa, ddqa, guess, label in (
            ("fourbar", fb, np.array([0.31]), np.array([2.0]), np.array([-3.0]), prev,
             "Newton from the previous sample's q"),
            ("floating rod", rod, np.array([0.41, 0.59]), np.array([0.7, -1.1]),
             np.array([-3.0, 5.0]), None, "Newton from q_reference")):
        res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, q_guess=guess)
        call, _, _ = yardstick(chain, res.q, res.dq, res.tau_a,
                               mu=1e-8 if name == "fourbar" else 0.0)
        rows.append({"name": f"pin.constraintDynamics (StdVec, preallocated), {name}",
                     "group": "yardstick", "cut": name, **timed(call, number=2000, repeat=reps)})
        rows.append({"name": f"noc.inverse_dynamics, {name}, {label}", "group": "point/weld",
                     "cut": name,
                     **timed(lambda chain=chain, qa=qa, dqa=dqa, ddqa=ddqa, guess=guess:
                             noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=guess),
                             number=300, repeat=reps)})
    return rows


def mechanism_rows(reps: int) -> tuple[list[dict], dict[str, str]]:
    """Rows of the mechanisms that load, and the error of each that does not."""
    rows, refused = [], {}
    for name, load in LOADERS.items():
        tic = time.perf_counter()
        try:
            chain = load()
        except noc.NocError as exc:
            refused[name] = f"{type(exc).__name__}: {str(exc)[:160]}"
            continue
        loaded = time.perf_counter() - tic
        rows.append({"name": f"load {name} (chain_from_*, no options), once", "group": "load",
                     "cut": name, "median": loaded, "q25": loaded, "q75": loaded, "runs": 1})
        # the tests' motion: a redundantly actuated one keeps its closures
        qa, dqa, ddqa = motion(name, chain, 0.02)
        res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
        call, _, _ = yardstick(chain, res.q[0], res.dq[0], res.tau_a[0], mu=1e-8)
        rows.append({"name": f"pin.constraintDynamics (StdVec, preallocated), {name}",
                     "group": "yardstick", "cut": name, **timed(call, number=1000, repeat=reps)})
        guess = res.q[0]
        rows.append({"name": f"noc.inverse_dynamics, {name}, one sample (q_guess its q)",
                     "group": "mechanism", "cut": name,
                     **timed(lambda chain=chain, guess=guess, x=(qa[0], dqa[0], ddqa[0]):
                             noc.inverse_dynamics(chain, *x, q_guess=guess), number=100,
                             repeat=reps)})
        t = timed(lambda chain=chain, x=(qa, dqa, ddqa): noc.inverse_dynamics(chain, *x),
                  number=3, repeat=reps)
        rows.append({"name": f"noc.inverse_dynamics, {name}, 20-sample motion, per sample",
                     "group": "mechanism", "cut": name,
                     **{k: (v / 20 if k != "runs" else v) for k, v in t.items()}})
    return rows, refused


def commit() -> str:
    """The last commit that changed noc/ (the code measured), with '+changes' if noc/ differs
    from it in the work tree, or 'unknown'."""
    try:
        head = subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%h", "--", "noc"],
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "noc"],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+changes" if dirty else "")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--output", default=str(ROOT / "benchmarks" /
                                                "closure_kinds_results.json"))
    args = parser.parse_args(argv)
    reps = 3 if args.quick else 7
    started = time.perf_counter()
    rows = point_weld_rows(reps)
    more, refused = mechanism_rows(reps)
    rows += more
    sticks = {r["cut"]: r["median"] for r in rows if r["group"] == "yardstick"}
    for r in rows:
        r["ratio_to_constraintDynamics"] = r["median"] / sticks["spherical"]
        if r["cut"] in sticks and r["group"] != "load":
            r["ratio_same_chain"] = r["median"] / sticks[r["cut"]]
    report = {"machine": machine(), "commit": commit(), "pinocchio": pin.__version__,
              "rows": rows, "not_loaded": refused, "quick": bool(args.quick),
              "load_average": list(os.getloadavg()), "run_time_s": time.perf_counter() - started,
              "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    Path(args.output).write_text(json.dumps(report, indent=2) + "\n")
    print(f"noc at commit {report['commit']}; {report['machine']['cpu']}, "
          f"{report['machine']['cores']} cores; load {report['load_average'][0]:.2f}")
    print(f"yardstick: constraintDynamics (spherical cut) {sticks['spherical'] * 1e6:.2f} us\n")
    print_rows(rows, 72)
    for name, why in refused.items():
        print(f"not loaded: {name}: {why}")
    print(f"\nrun time {report['run_time_s']:.1f} s; wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
