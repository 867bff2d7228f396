"""``psp3 simulate``: forward dynamics simulation, open loop or under computed-torque control.

The plant is the robot (optionally carrying an unmodelled payload on its platform); the
controller's model is always the nominal robot. The motion is integrated by
:func:`noc.simulate.simulate` (eq. 33 in the actuated coordinates, the loops closed at every
step). Writes a CSV (t, a1..3, da1..3, a_ref1..3, tau1..3, energy, work) and optionally a plot
of the tracking error and the energy balance.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from noc.simulate import simulate

from .._io import short, write_csv
from ..errors import UsageError
from ..model import CUTS
from ._common import (
    MAX_SAMPLES,
    CheckFailed,
    check_memory,
    integer,
    load_trajectory,
    number,
    outputs,
    param_option,
)
from ._common import params as cli_params

__all__ = ["register", "run"]

EXAMPLES = """\
examples:
  psp3 simulate -t aggressive --perturb 0.005 -o sim.csv --plot sim.png
  psp3 simulate -t seed --controller open-loop -o sim.csv
  psp3 simulate -t aggressive --payload-mass 0.2 --kp 400 --kd 40 -o sim.csv --plot sim.png
  psp3 simulate -t my_motion.csv --duration 1.5 -o sim.csv
"""


def _motion(name: str, params):
    """The reference as a Motion: a named one, or a CSV trajectory interpolated."""
    from .. import trajectories
    from ..control import InterpolatedMotion

    if name in trajectories.NAMES:
        return trajectories.named(name, params)
    return InterpolatedMotion(load_trajectory(name, params, None))


def _perturbation(values: list[float] | None) -> np.ndarray:
    if not values:
        return np.zeros(3)
    if len(values) == 1:
        return np.array([values[0], 0.0, 0.0])
    if len(values) == 3:
        return np.array(values, dtype=float)
    raise UsageError(f"--perturb takes 1 value (a1) or 3 values (a1 a2 a3) [m]; got {len(values)}")


#: Bounds of the numeric options (beyond them a run only overflows or stalls).
MAX_KP, MAX_KD = 1e8, 1e5  # [1/s^2], [1/s]
RTOL_RANGE, ATOL_RANGE = (1e-13, 0.1), (1e-300, 1.0)
MAX_DURATION = 1e4  # [s]
#: Memory per output sample of a simulation, an upper estimate [bytes].
BYTES_PER_OUTPUT = 2000


def _check_args(args: argparse.Namespace) -> None:
    if args.controller == "open-loop" and (args.kp is not None or args.kd is not None):
        raise UsageError("--kp and --kd apply to --controller computed-torque only")
    check_memory(args.samples, BYTES_PER_OUTPUT, "output samples")


class _Progress:
    """A tqdm bar on stderr over the simulated time."""

    def __init__(self, t0: float, t1: float, enabled: bool):
        self.t0, self.bar = t0, None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=round(t1 - t0, 6), desc="simulate", unit="s sim",
                            file=sys.stderr, disable=None, leave=False,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3f}/{total:.3f} s "
                                       "[{elapsed}<{remaining}]")

    def __call__(self, t: float) -> None:
        if self.bar is not None:
            self.bar.update(max(0.0, min(t - self.t0, self.bar.total) - self.bar.n))

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(args: argparse.Namespace) -> None:
    """Simulate a trajectory open loop or under computed-torque control; write CSV and plot."""
    from ..control import ComputedTorque, Feedforward, InterpolatedMotion, with_payload
    from ..robot import Psp3

    _check_args(args)
    paths = outputs({"--trajectory": args.trajectory},
                    {"--output": args.output, "--plot": args.plot}, args.force,
                    images=("--plot",))
    csv_path, png_path = paths["--output"], paths["--plot"]
    params = cli_params(args.param)
    robot = Psp3(params)
    plant = with_payload(robot, args.payload_mass)
    motion = _motion(args.trajectory, params)
    sampled = isinstance(motion, InterpolatedMotion)
    start = motion.start if sampled else 0.0
    duration = motion.duration if args.duration is None else float(args.duration)
    if sampled and duration > motion.duration * (1.0 + 1e-12):
        raise UsageError(f"--duration {duration:g} s is longer than the trajectory in "
                     f"{args.trajectory} ({motion.duration:g} s)")
    t1 = start + duration
    from ..fast import FastDynamics

    model, chain = robot.chain(args.cut), plant.chain(args.cut)
    # the compiled dynamics computes the same numbers as the NOC layer on every cut (tested)
    model_fast, plant_fast = FastDynamics(robot.params), FastDynamics(plant.params)
    if args.controller == "computed-torque":
        kp = 400.0 if args.kp is None else args.kp
        kd = 40.0 if args.kd is None else args.kd
        forces = ComputedTorque(chain, motion, kp, kd, model_chain=model,
                                inverse=model_fast.inverse)
        label = f"computed-torque (kp={kp:g} 1/s^2, kd={kd:g} 1/s)"
    else:
        forces = Feedforward(model, motion, inverse=model_fast.inverse)
        label = "open loop (feedforward from the nominal model)"
    a0, da0, _ = motion.state(start)
    qa0 = a0 + _perturbation(args.perturb)
    t_eval = np.linspace(start, t1, args.samples)
    progress = _Progress(start, t1, not args.quiet)
    tic = time.perf_counter()
    try:
        res = simulate(chain, qa0, da0, (start, t1), forces, t_eval=t_eval, rtol=args.rtol,
                       atol=args.atol, progress=progress, dynamics=plant_fast.forward)
    finally:
        progress.close()
    elapsed = time.perf_counter() - tic
    ref = motion.evaluate(res.t)
    error = res.qa - ref.a
    columns: dict[str, np.ndarray] = {"t": res.t}
    for prefix, arr in (("a", res.qa), ("da", res.dqa), ("a_ref", ref.a), ("tau", res.tau_a)):
        for i in range(3):
            columns[f"{prefix}{i + 1}"] = arr[:, i]
    columns["energy"] = res.total
    columns["work"] = res.work
    write_csv(csv_path, columns, overwrite=args.force)
    written = [csv_path]
    title = (f"Simulation of {args.trajectory} ({args.cut} cut, payload "
             f"{args.payload_mass:g} kg): {label}")
    if png_path is not None:
        from ..viz import plots
        from ..viz.simulation import simulation_figure

        plots.save(simulation_figure(res.t, error, res.total, res.work,
                                     title=title.replace(": ", "\n", 1)), png_path,
                   overwrite=args.force)
        written.append(png_path)
    norm = np.abs(error).max(axis=1)
    print(title)
    print(f"simulated {t1 - start:g} s in {elapsed:.2f} s ({res.nfev} evaluations, rtol "
          f"{args.rtol:g}, atol {args.atol:g})")
    print(f"tracking error max |a - a_ref|: {norm.max():.3e} m (initial {norm[0]:.3e} m, "
          f"final {norm[-1]:.3e} m)")
    print(f"work over the run: {res.work[-1]:+.6f} J")
    failed = []
    if args.no_check:
        print("checks: not run (--no-check)")
    else:
        print("checks:")
        for text, value, limit, unit in _checks(res, args.rtol, args.atol):
            verdict = "PASS" if value <= limit else "FAIL"
            print(f"  {text:<44s} {value:9.2e} {unit:<2s} threshold {limit:7.1e}  {verdict}")
            if verdict == "FAIL":
                failed.append(f"{text} ({value:.2e} > {limit:.1e} {unit})")
    print("")
    print("wrote " + ", ".join(short(p) for p in written))
    if failed:
        raise CheckFailed(f"{len(failed)} check(s) FAILED: {'; '.join(failed)} (use --no-check "
                          "to skip the checks)")


#: Factor between the integrator's tolerances and the energy-balance threshold.
ENERGY_SAFETY = 100.0


def _checks(res, rtol: float, atol: float) -> list[tuple[str, float, float, str]]:
    """(what, residual, threshold, unit) of the simulation's checks.

    The work is integrated with the motion, so the balance W - D - (E - E0) is an integration
    error: the threshold is :data:`ENERGY_SAFETY` (rtol scale + atol), with scale the largest of
    the work and the energy change [J]. The closure residual is that of the completion, which
    accepts max(1e3 tol, 1e-10).
    """
    scale = float(max(np.abs(res.work).max(), np.abs(res.total - res.total[0]).max(),
                      1e-6 * np.abs(res.total).max()))
    energy_limit = ENERGY_SAFETY * (rtol * scale + atol)
    closure_limit = max(1e3 * res.chain.tol, 1e-10)
    return [("work - dissipation = change of energy", float(np.abs(res.energy_balance).max()),
             energy_limit, "J"),
            ("loop closure residual", float(res.max_closure_residual), closure_limit, "m")]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``simulate`` command to the ``psp3`` parser's subcommands."""
    sim = subparsers.add_parser(
        "simulate", help="forward dynamics simulation, open loop or computed-torque",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EXAMPLES,
        description="Integrate the closed chain's dynamics (eq. 33) under actuator forces:\n"
        "the feedforward of the reference (open loop), or computed-torque control (NOC\n"
        "feedforward plus PD on a1..a3). The plant may carry a payload that the controller\n"
        "does not know of. Writes t, a1..3, da1..3, a_ref1..3, tau1..3, energy, work\n"
        "[s, m, m/s, m, N, J, J].")
    sim.add_argument("--trajectory", "-t", required=True,
                     help="reference: seed | aggressive | FILE.csv (t, a1..a3 [, da, dda])")
    sim.add_argument("--controller", choices=("open-loop", "computed-torque"),
                     default="computed-torque", help="default computed-torque")
    sim.add_argument("--kp", type=number(0.0, MAX_KP, unit="1/s^2"),
                     help=f"position gain in [0, {MAX_KP:g}] 1/s^2 (default 400)")
    sim.add_argument("--kd", type=number(0.0, MAX_KD, unit="1/s"),
                     help=f"velocity gain in [0, {MAX_KD:g}] 1/s (default 40: critical)")
    sim.add_argument("--payload-mass", type=number(-1e3, 1e3, unit="kg"), default=0.0,
                     metavar="KG",
                     help="unmodelled payload at the platform centre [kg] (default 0)")
    sim.add_argument("--perturb", type=number(-1.0, 1.0, unit="m"), nargs="+", metavar="M",
                     help="initial position error [m]: one value for a1, or three")
    sim.add_argument("--cut", choices=CUTS, default="spherical",
                     help="how the loops are opened (default spherical)")
    sim.add_argument("--duration", type=number(0.0, MAX_DURATION, low_open=True, unit="s"),
                     metavar="S", help="simulated time [s] (default the trajectory's duration)")
    sim.add_argument("--samples", type=integer(2, MAX_SAMPLES), default=1001,
                     help="output samples, uniform over the duration (default 1001)")
    sim.add_argument("--rtol", type=number(*RTOL_RANGE), default=1e-10,
                     help=f"relative tolerance in [{RTOL_RANGE[0]:g}, {RTOL_RANGE[1]:g}] "
                     "(default 1e-10)")
    sim.add_argument("--atol", type=number(*ATOL_RANGE), default=1e-12,
                     help="absolute tolerance in [1e-300, 1] (default 1e-12)")
    param_option(sim, "robot parameter override (repeatable), e.g. slider_mass=0.7")
    sim.add_argument("--output", "-o", required=True, help="CSV file to write")
    sim.add_argument("--plot", help="PNG of the tracking error and the energy balance")
    sim.add_argument("--force", action="store_true", help="overwrite existing output files")
    sim.add_argument("--no-check", action="store_true",
                     help="skip the checks (by default a failed check exits with status 1)")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")
    sim.set_defaults(func=run)
    return sim
