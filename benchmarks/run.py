"""Benchmarks of psp3-noc: one table, and benchmarks/results.json.

Run from the repository's top folder: ``python benchmarks/run.py`` (``--quick`` for a short
run). Every row is measured in this process, side by side, as the median and the spread
(25th-75th percentile) of repeated timings. Ratios are taken against the yardstick, one call of
``pinocchio.constraintDynamics`` on the same chain made the fastest way (preallocated data,
``StdVec_RigidConstraintModel`` / ``StdVec_RigidConstraintData`` containers), because the
machines are noisy and absolute times drift.

Not part of the test suite: it asserts nothing. The targets of the performance issues are
printed next to the measured ratios. Rows of the generic ``noc`` functions also carry the ratio
to the yardstick of their own chain (``ratio_same_chain``): the issue's targets are stated that
way. The four-bar's yardstick uses a proximal mu of 1e-8 (its point closure has a redundant
row, on which mu = 0 returns NaN), still one proximal iteration.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
import timeit
import tracemalloc
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # the four-bar and floating-rod test chains
sys.path.insert(0, str(ROOT / "benchmarks"))  # kernel.py and the modules it gathers

import floatingrod  # noqa: E402
import fourbar  # noqa: E402
from machine_info import machine  # noqa: E402  (also imported from here by the others)

import noc  # noqa: E402
from noc import regularized_chain, rigid_constraints  # noqa: E402
from psp3_pin import Psp3  # noqa: E402
from psp3_pin.control import ComputedTorque, Feedforward  # noqa: E402
from psp3_pin.fast import FastDynamics  # noqa: E402
from psp3_pin.trajectories import aggressive  # noqa: E402

CUTS = ("spherical", "platform", "floating")


def timed(fn, *, number: int, repeat: int) -> dict:
    """Seconds per call: median and 25-75 % spread over ``repeat`` runs of ``number`` calls."""
    runs = [t / number for t in timeit.repeat(fn, number=number, repeat=repeat)]
    q = statistics.quantiles(runs, n=4) if len(runs) >= 2 else [runs[0]] * 3
    return {"median": statistics.median(runs), "q25": q[0], "q75": q[2], "runs": len(runs)}


def yardstick(chain: noc.ClosedChain, q, v, tau, mu: float = 0.0) -> tuple:
    """constraintDynamics the fastest way on the chain's model (regularised if needed)."""
    reg, _ = regularized_chain(chain)
    model = reg.model
    data = model.createData()
    cms, _ = rigid_constraints(reg)
    cmv, cdv = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
    for c in cms:
        cmv.append(c)
        cdv.append(c.createData())
    pin.initConstraintDynamics(model, data, cmv, cdv)
    settings = pin.ProximalSettings(1e-12, mu, 1)
    full = np.zeros(model.nv)
    full[reg.idx_a] = tau

    def call():
        return pin.constraintDynamics(model, data, q, v, full, cmv, cdv, settings)

    return call, model, data


def _state_use(chain: noc.ClosedChain, a, da, dda) -> None:
    """Several quantities at one sample from one noc.State."""
    s = noc.State.from_actuated(chain, a, da, dda)
    s.L, s.T(), s.inverse_dynamics(), s.closure_forces(), s.generalized_inertia()


def _central_derivatives(chain: noc.ClosedChain, qa, dqa, ddqa, guess, h: float = 1e-6
                          ) -> list:
    """d tau_a / d (qa, dqa, ddqa) by central differences of noc.inverse_dynamics (6 na calls)."""
    args, out = [qa, dqa, ddqa], []
    for slot in range(3):
        for j in range(chain.na):
            plus, minus = list(args), list(args)
            e = np.zeros(chain.na)
            e[j] = h
            plus[slot], minus[slot] = args[slot] + e, args[slot] - e
            out.append((noc.inverse_dynamics(chain, *plus, q_guess=guess)
                        - noc.inverse_dynamics(chain, *minus, q_guess=guess)) / (2.0 * h))
    return out


def _test_chains() -> dict:
    """name -> (chain, qa, dqa, ddqa, q_guess): the four-bar continued from the previous
    sample (qa 0.01 rad further) and the floating rod by Newton from its reference."""
    m = fourbar.model()
    fb = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    prev = fb.complete(np.array([0.30]), fourbar.guess(0.30))
    rm = floatingrod.model()
    rod = noc.ClosedChain(rm, noc.find_closures(rm), floatingrod.ACTUATED,
                          q_reference=floatingrod.closed_form(rm, np.array([0.4, 0.6])))
    return {"fourbar": (fb, np.array([0.31]), np.array([2.0]), np.array([-3.0]), prev),
            "floating rod": (rod, np.array([0.41, 0.59]), np.array([0.7, -1.1]),
                             np.array([-3.0, 5.0]), None)}


def print_rows(rows: list[dict], width: int = 78) -> None:
    """Print the rows: name, median, 25-75 % spread, ratio to constraintDynamics and to the
    same chain's own call (the benchmarks of benchmarks/ share this table)."""
    print(f"{'row':<{width}s} {'median':>10s} {'25-75 %':>17s} {'x cD':>8s} {'x own':>7s}")
    for r in rows:
        unit = "us" if r["median"] < 0.1 else "s "
        scale = 1e6 if unit == "us" else 1.0
        spread = f"{r['q25'] * scale:.3g}-{r['q75'] * scale:.3g}"
        own = f"{r['ratio_same_chain']:7.3g}" if "ratio_same_chain" in r else ""
        print(f"{r['name'][:width]:<{width}s} {r['median'] * scale:8.3g}{unit} {spread:>17s} "
              f"{r['ratio_to_constraintDynamics']:8.3g} {own}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and no 1e5 loop")
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "results.json"))
    args = parser.parse_args(argv)
    reps = 5 if args.quick else 9
    started = time.perf_counter()

    robot = Psp3()
    fast = FastDynamics(robot)
    traj = aggressive().sample(201)
    a, da, dda = traj.a[37].copy(), traj.da[37].copy(), traj.dda[37].copy()
    rows: list[dict] = []

    def add(name: str, group: str, t: dict, per: str = "call", extra: dict | None = None):
        rows.append({"name": name, "group": group, "per": per, **t, **(extra or {})})

    # yardsticks and single-sample calls, per cut
    sticks = {}
    for cut in CUTS:
        chain = robot.chain(cut)
        res = noc.inverse_dynamics_result(chain, a, da, dda)
        call, model, data = yardstick(chain, res.q, res.dq, res.tau_a)
        sticks[cut] = timed(call, number=2000, repeat=reps)
        add(f"pin.constraintDynamics (StdVec, preallocated), {cut} cut", "yardstick",
            sticks[cut], extra={"cut": cut})
        tree = chain.model
        tdata = tree.createData()
        add(f"pin.rnea on the open tree, {cut} cut", "yardstick",
            timed(lambda tree=tree, tdata=tdata, res=res: pin.rnea(tree, tdata, res.q, res.dq,
                                                                   res.ddq),
                  number=5000, repeat=reps), extra={"cut": cut})
        for method in ("fast", "noc"):
            add(f"noc.inverse_dynamics method={method}, {cut} cut (with completion)", "single",
                timed(lambda chain=chain, method=method: noc.inverse_dynamics(
                    chain, a, da, dda, method=method), number=300, repeat=reps),
                extra={"cut": cut})
        tau_cut = res.tau_a
        add(f"noc.forward_dynamics, {cut} cut", "single",
            timed(lambda chain=chain, tau_cut=tau_cut: noc.forward_dynamics(chain, a, da,
                                                                            tau_cut),
                  number=300, repeat=reps), extra={"cut": cut})
        add(f"noc.joint_space_model, {cut} cut", "single",
            timed(lambda chain=chain: noc.joint_space_model(chain, a, da), number=200,
                  repeat=reps), extra={"cut": cut})
        add(f"noc.State.from_actuated + 5 quantities (L, T, tau_a, lambda, I), {cut} cut",
            "single", timed(lambda chain=chain: _state_use(chain, a, da, dda), number=200,
                            repeat=reps), extra={"cut": cut})
    # the test chains: the four-bar (Newton from the previous sample's q) and the floating rod
    for name, (chain, qa, dqa, ddqa, prev) in _test_chains().items():
        res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, q_guess=prev)
        call, _, _ = yardstick(chain, res.q, res.dq, res.tau_a,
                               mu=1e-8 if name == "fourbar" else 0.0)
        sticks[name] = timed(call, number=2000, repeat=reps)
        add(f"pin.constraintDynamics (StdVec, preallocated), {name}", "yardstick",
            sticks[name], extra={"cut": name})
        label = ("Newton from the previous sample's q" if prev is not None
                 else "Newton from q_reference")
        add(f"noc.inverse_dynamics, {name}, {label}", "single",
            timed(lambda chain=chain, qa=qa, dqa=dqa, ddqa=ddqa, prev=prev:
                  noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=prev),
                  number=300, repeat=reps), extra={"cut": name})
    # issue 16: the generic derivatives in the actuated coordinates, per cut and on the
    # four-bar (Newton from the previous sample's q), beside central differences of
    # noc.inverse_dynamics (6 na calls) on the same sample
    fb = _test_chains()["fourbar"]
    for name, (dchain, qa, dqa, ddqa, prev) in [
            *((cut, (robot.chain(cut), a, da, dda, None)) for cut in CUTS), ("fourbar", fb)]:
        label = f"{name} cut" if name in CUTS else name
        add(f"noc.inverse_dynamics_derivatives, {label}", "derivatives",
            timed(lambda dchain=dchain, qa=qa, dqa=dqa, ddqa=ddqa, prev=prev:
                  noc.inverse_dynamics_derivatives(dchain, qa, dqa, ddqa, q_guess=prev),
                  number=200, repeat=reps), extra={"cut": name})
        tau_d = noc.inverse_dynamics(dchain, qa, dqa, ddqa, q_guess=prev)
        add(f"noc.forward_dynamics_derivatives, {label}", "derivatives",
            timed(lambda dchain=dchain, qa=qa, dqa=dqa, tau_d=tau_d, prev=prev:
                  noc.forward_dynamics_derivatives(dchain, qa, dqa, tau_d, q_guess=prev),
                  number=200, repeat=reps), extra={"cut": name})
        add(f"central differences of noc.inverse_dynamics ({6 * dchain.na} calls), {label}",
            "derivatives",
            timed(lambda dchain=dchain, qa=qa, dqa=dqa, ddqa=ddqa, prev=prev:
                  _central_derivatives(dchain, qa, dqa, ddqa, prev),
                  number=20, repeat=reps), extra={"cut": name})
    chain = robot.chain("spherical")
    tau = noc.inverse_dynamics(chain, a, da, dda)
    fast.inverse(a, da, dda)
    add("FastDynamics.inverse (compiled), one sample", "single",
        timed(lambda: fast.inverse(a, da, dda), number=20000, repeat=reps),
        extra={"cut": "any"})
    add("FastDynamics.forward (compiled), one sample", "single",
        timed(lambda: fast.forward(a, da, tau), number=20000, repeat=reps),
        extra={"cut": "any"})

    # batches of the aggressive trajectory
    loop = timed(lambda: [noc.inverse_dynamics(chain, traj.a[k], traj.da[k], traj.dda[k])
                          for k in range(100)], number=1, repeat=reps)
    loop = {k: (v / 100 if k != "runs" else v) for k, v in loop.items()}
    add("Python loop over noc.inverse_dynamics (single samples), per sample", "batch", loop,
        per="sample")
    loop_fast = timed(lambda: [fast.inverse(traj.a[k], traj.da[k], traj.dda[k])
                               for k in range(200)], number=10, repeat=reps)
    loop_fast = {k: (v / 200 if k != "runs" else v) for k, v in loop_fast.items()}
    add("Python loop over FastDynamics.inverse (single samples), per sample", "batch",
        loop_fast, per="sample")
    for n in (10_000, 100_000):
        big = aggressive().sample(n)
        A, V, W = (np.ascontiguousarray(x) for x in (big.a, big.da, big.dda))
        t = timed(lambda A=A, V=V, W=W: fast.inverse(A, V, W), number=1,
                  repeat=max(3, reps // 2))
        add(f"FastDynamics.inverse, batch of {n}, per sample", "batch",
            {k: (v / n if k != "runs" else v) for k, v in t.items()}, per="sample",
            extra={"n": n})
        if n == 10_000:
            tb = timed(lambda A=A, V=V, W=W: noc.inverse_dynamics(chain, A[:1000], V[:1000],
                                                                  W[:1000]),
                       number=1, repeat=3)
            add("noc.inverse_dynamics on a (1000, 3) batch (generic), per sample", "batch",
                {k: (v / 1000 if k != "runs" else v) for k, v in tb.items()}, per="sample")
    # issue 15: identification of 10^4 samples, the regressor and the two weighted
    # least-squares passes (derivatives given, friction, the base parameters found before)
    ident = aggressive().sample(10_000)
    A, V, W = (np.ascontiguousarray(x) for x in (ident.a, ident.da, ident.dda))
    tau_id = fast.inverse(A, V, W)
    id_base = noc.base_parameters(chain, friction=True)
    add("noc.identify, 1e4 samples (regressor + WLS, friction, derivatives given), spherical",
        "identification",
        timed(lambda A=A, V=V, W=W: noc.identify(chain, A, tau_id, dqa=V, ddqa=W, friction=True,
                                                 base=id_base), number=1, repeat=3),
        per="run", extra={"cut": "spherical", "n": 10_000})
    # issue 25: identify from positions only (GCV spline), 10^4 and 10^5 samples, wall time
    import identification as identification_bench  # benchmarks/identification.py

    rows.extend(identification_bench.rows(args.quick))
    big = aggressive().sample(100_000)
    A, V, W = (np.ascontiguousarray(x) for x in (big.a, big.da, big.dda))
    tracemalloc.start()
    out = fast.inverse(A, V, W)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    del out
    inputs = A.nbytes + V.nbytes + W.nbytes

    # the 2 s forward simulation of the aggressive motion at rtol 1e-10
    motion = aggressive()
    a0, v0, _ = motion.state(0.0)
    sims = {}
    for label, forces, dynamics in (
            ("open loop (feedforward), dynamics=FastDynamics.forward",
             Feedforward(chain, motion, inverse=fast.inverse), fast.forward),
            ("computed torque, 5 mm start error, dynamics=FastDynamics.forward",
             ComputedTorque(chain, motion, 400.0, 40.0, inverse=fast.inverse), fast.forward),
            ("open loop (feedforward), generic noc.forward_dynamics",
             Feedforward(chain, motion, inverse=fast.inverse), None)):
        start = a0 + (np.array([0.005, 0.0, 0.0]) if "computed" in label else 0.0)
        times = []
        for _ in range(3):
            tic = time.perf_counter()
            res = noc.simulate(chain, start, v0, (0.0, 2.0), forces,
                               t_eval=np.linspace(0, 2, 201), dynamics=dynamics)
            times.append(time.perf_counter() - tic)
        sims[label] = {"median": statistics.median(times), "q25": min(times),
                       "q75": max(times), "runs": 3, "nfev": int(res.nfev)}
        add(f"noc.simulate 2 s aggressive, rtol 1e-10: {label}", "simulation", sims[label],
            per="run")

    # issue 16: the compiled derivatives of the inverse dynamics, one sample and a batch,
    # as a ratio to FastDynamics.inverse on the same input (target < 5 x for one sample)
    inv_one = next(r for r in rows if r["name"].startswith("FastDynamics.inverse (comp"))
    fast.inverse_derivatives(a, da, dda)
    t = timed(lambda: fast.inverse_derivatives(a, da, dda), number=20000, repeat=reps)
    add("FastDynamics.inverse_derivatives (compiled), one sample", "single", t,
        extra={"cut": "any", "ratio_to_inverse": t["median"] / inv_one["median"]})
    A, V, W = (np.ascontiguousarray(x) for x in (traj.a, traj.da, traj.dda))
    t_inv = timed(lambda: fast.inverse(A, V, W), number=200, repeat=reps)
    t = timed(lambda: fast.inverse_derivatives(A, V, W), number=50, repeat=reps)
    n = len(A)
    add(f"FastDynamics.inverse_derivatives, batch of {n}, per sample", "batch",
        {k: (v / n if k != "runs" else v) for k, v in t.items()}, per="sample",
        extra={"n": n, "ratio_to_inverse": t["median"] / t_inv["median"]})

    from kernel import kernel_rows, kernel_targets  # issue 26: both paths, the scaling

    rows += kernel_rows(args.quick)
    stick = sticks["spherical"]["median"]
    for r in rows:
        r["ratio_to_constraintDynamics"] = r["median"] / stick
        if r.get("cut") in sticks:
            r["ratio_same_chain"] = r["median"] / sticks[r["cut"]]["median"]

    def same(prefix: str) -> float:
        return next(r for r in rows if r["name"].startswith(prefix))["ratio_same_chain"]
    single_fast = next(r for r in rows if r["name"].startswith("FastDynamics.inverse (comp"))
    batch = next(r for r in rows if r["name"].startswith("FastDynamics.inverse, batch of 100000"))
    loop_generic = next(r for r in rows if r["name"].startswith("Python loop over noc"))
    loop_single_fast = next(r for r in rows if r["name"].startswith("Python loop over Fast"))
    targets = {
        "single-sample inverse dynamics <= 1.5 x constraintDynamics":
            single_fast["median"] / stick,
        "batch per sample <= 0.075 x constraintDynamics": batch["median"] / stick,
        "batch throughput >= 20 x a Python loop over noc.inverse_dynamics":
            loop_generic["median"] / batch["median"],
        "batch throughput >= 20 x a Python loop over FastDynamics.inverse":
            loop_single_fast["median"] / batch["median"],
        f"peak memory of the 1e5 batch [bytes] (inputs are {inputs} bytes)": peak,
        # issue 12, ratios to constraintDynamics on the same chain, validation included
        "noc.inverse_dynamics, spherical cut, with completion <= 5 x":
            same("noc.inverse_dynamics method=fast, spherical"),
        "noc.inverse_dynamics, platform cut <= 6 x":
            same("noc.inverse_dynamics method=fast, platform"),
        "noc.inverse_dynamics, floating cut <= 6 x":
            same("noc.inverse_dynamics method=fast, floating"),
        "noc.inverse_dynamics, four-bar, Newton from the previous q <= 12 x":
            same("noc.inverse_dynamics, fourbar"),
        "noc.forward_dynamics, spherical cut <= 6 x": same("noc.forward_dynamics, spherical"),
        "noc.joint_space_model, spherical cut <= 8 x":
            same("noc.joint_space_model, spherical"),
        "noc.inverse_dynamics method=noc (eq. 30), spherical cut <= 15 x":
            same("noc.inverse_dynamics method=noc, spherical"),
        # issue 16, ratio to FastDynamics.inverse on the same sample
        # issue 15: "10^4 samples identify in a few seconds" [s]
        "noc.identify, 1e4 samples of the 3-PSP, seconds (a few)":
            next(r for r in rows if r["name"].startswith("noc.identify, 1e4"))["median"],
        **{f"noc.identify, {r['n']:.0e} samples from positions only, seconds <= "
           f"{r['target_s']:g}": r["median"] for r in rows if r["group"] == "identification"
           and "positions only" in r["name"]},
        "FastDynamics.inverse_derivatives, one sample <= 5 x FastDynamics.inverse":
            next(r for r in rows if r["name"].startswith("FastDynamics.inverse_derivatives ("))[
                "ratio_to_inverse"],
    }
    # issue 16, the generic derivatives: against noc.inverse_dynamics on the same chain
    # (validation included), and against central differences of it
    for name, inv in (("spherical", "noc.inverse_dynamics method=fast, spherical"),
                      ("platform", "noc.inverse_dynamics method=fast, platform"),
                      ("floating", "noc.inverse_dynamics method=fast, floating"),
                      ("fourbar", "noc.inverse_dynamics, fourbar")):
        label = f"{name} cut" if name in CUTS else name
        deriv = same(f"noc.inverse_dynamics_derivatives, {label}")
        targets[f"noc.inverse_dynamics_derivatives, {label} <= 3 x noc.inverse_dynamics"] = \
            deriv / same(inv)
        calls = 6 * (1 if name == "fourbar" else 3)
        targets[f"central differences / noc.inverse_dynamics_derivatives, {label} >= 20 x"] = \
            same(f"central differences of noc.inverse_dynamics ({calls} calls), {label}") / deriv
    targets.update(kernel_targets(rows))
    elapsed = time.perf_counter() - started
    report = {"machine": machine(), "rows": rows, "targets": targets,
              "peak_memory_1e5_bytes": peak, "inputs_1e5_bytes": inputs,
              "run_time_s": elapsed, "quick": bool(args.quick),
              "load_average": list(os.getloadavg()),
              "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    Path(args.output).write_text(json.dumps(report, indent=2) + "\n")

    print(f"machine: {report['machine']['cpu']}, {report['machine']['cores']} cores, "
          f"Python {report['machine']['python']}, pinocchio {report['machine']['pinocchio']}")
    print(f"yardstick: constraintDynamics (spherical cut) {stick * 1e6:.2f} us\n")
    print_rows(rows)
    print("\ntargets:")
    for k, v in targets.items():
        print(f"  {k}: {v:.3g}")
    print(f"\nrun time {elapsed:.1f} s; wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
