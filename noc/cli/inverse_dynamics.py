"""``noc inverse-dynamics``: the actuator forces of a motion of the actuated joints, checked.

The trajectory is read in chunks (:mod:`noc.cli._trajectory`), the forces computed and
written :data:`CHUNK` samples at a time (:func:`noc.cli.output.csv_rows`), so that memory
holds the motion's arrays but not a state per sample. The command prints the assembly it
used, a summary with units, the checks of :mod:`noc.cli._checks` (exit status 1 if one
fails; ``--no-check`` skips them) and warnings where the forces or speeds exceed the limits
the robot's file states (:mod:`noc.cli._limits`).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Callable

import numpy as np

import noc
from noc.model.tracking import NEAR_SINGULAR, mode_of

from . import _checks
from ._common import (
    CheckFailed,
    UsageError,
    add_robot,
    configuration_names,
    inputs,
    joint_unit,
    load_robot,
    parse_q_guess,
    speed_unit,
    warn,
)
from ._limits import Limit, file_limits
from ._model import read_model
from ._trajectory import Trajectory, read_trajectory
from .output import STDOUT, check_distinct, check_writable, csv_rows, short
from .resources import Progress, check_memory

__all__ = ["BYTES_PER_SAMPLE", "CHUNK", "LONG_RUN", "register", "run"]

#: Samples computed and written at a time.
CHUNK = 2_000
#: Runs of at least this many samples show a progress bar also when stderr is not a terminal.
LONG_RUN = 100_000
#: Memory per sample of a run [bytes], measured: the peak RSS (``resource.getrusage``,
#: ``ru_maxrss``) of ``noc inverse-dynamics`` (checks on) on the four-bar fixture
#: (``tests/data/loaders/fourbar.xml``) with spline derivatives was 164,340 KiB at 20,000
#: samples and 181,116 KiB at 100,000: 16,776 KiB over 80,000 samples, 215 bytes per sample
#: (the trajectory's arrays, their line numbers, the spline's derivatives). The estimate
#: takes about twice that per actuated joint (each adds three columns and a spline).
BYTES_PER_SAMPLE = 450


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command's parser."""
    p = sub.add_parser("inverse-dynamics", help="the actuator forces [N] and torques [N m] "
                       "of a motion of the actuated joints, checked against Pinocchio's "
                       "constraintDynamics")
    add_robot(p)
    p.add_argument("--trajectory", metavar="FILE.csv", required=True,
                   help="columns t [s] and one per actuated joint [m or rad], optionally "
                        "d<joint> and dd<joint> for all of them")
    p.add_argument("--output", "-o", metavar="FILE.csv", required=True,
                   help="columns t and tau_<joint> [N or N m]; '-' writes the CSV to the "
                        "standard output (the report then goes to stderr)")
    p.add_argument("--model", metavar="MODEL.json",
                   help="the forces of an identified model (noc identify --output): its "
                        "consistent inertias and friction, with their standard deviations "
                        "(columns tau_<joint>_std) and a warning where the motion leaves the "
                        "identified range")
    p.add_argument("--force", action="store_true", help="replace an existing output")
    p.add_argument("--no-check", action="store_true",
                   help="skip the checks (constraintDynamics, closure residuals)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


class _Peaks:
    """Running peaks of |tau| and |dqa| per joint, and the samples beyond each limit."""

    def __init__(self, na: int, efforts: list[Limit | None], speeds: list[Limit | None]):
        self.tau = np.zeros(na)
        self.tau_at = np.zeros(na, dtype=int)
        self.limits = {"force": efforts, "speed": speeds}
        self.over = {kind: [[0, -1, -1] for _ in range(na)] for kind in self.limits}
        self.peak = {kind: np.zeros(na) for kind in self.limits}
        self.peak_at = {kind: np.zeros(na, dtype=int) for kind in self.limits}
        self.near: list[int] = []  # samples near a parallel singularity

    def add(self, start: int, tau: np.ndarray, dqa: np.ndarray) -> None:
        mag = np.abs(tau)
        for kind, values in (("force", mag), ("speed", np.abs(dqa))):
            k = np.argmax(values, axis=0)
            for j, limit in enumerate(self.limits[kind]):
                if values[k[j], j] > self.peak[kind][j]:
                    self.peak[kind][j], self.peak_at[kind][j] = values[k[j], j], start + k[j]
                if limit is None:
                    continue
                beyond = np.flatnonzero(values[:, j] > limit.value)
                if beyond.size:
                    record = self.over[kind][j]
                    record[0] += beyond.size
                    record[1] = start + beyond[0] if record[1] < 0 else record[1]
                    record[2] = start + beyond[-1]
        self.tau, self.tau_at = self.peak["force"], self.peak_at["force"]

    def warnings(self, joints: list[str], units: list[str], traj: Trajectory) -> list[str]:
        out = []
        for kind in ("force", "speed"):
            for j, limit in enumerate(self.limits[kind]):
                count, first, last = self.over[kind][j]
                if limit is None or not count:
                    continue
                unit = units[j] if kind == "force" else ("m/s" if units[j] == "N" else "rad/s")
                peak, at = self.peak[kind][j], self.peak_at[kind][j]
                what = "tau" if kind == "force" else "speed"
                out.append(f"{joints[j]}: peak |{what}| {peak:.6g} {unit} at t = "
                           f"{traj.t[at]:.6g} s exceeds the limit {limit.value:.6g} {unit} "
                           f"({limit.source}) at {count} of {len(traj.t)} samples, lines "
                           f"{traj.lines[first]} to {traj.lines[last]} (t = "
                           f"{traj.t[first]:.6g} to {traj.t[last]:.6g} s)")
        return out


def located(exc: noc.NocError, traj: Trajectory, offset: int, chain: noc.ClosedChain
            ) -> UsageError:
    """A sample's error as one line naming the file, the line and the time.

    The API's advice (``q_guess``) becomes the command line's (``--q-guess``).
    """
    text = str(exc.args[0]) if exc.args else str(exc)
    sample = getattr(exc, "sample", None)
    prefix = f"sample {sample}: "
    if sample is not None and text.startswith(prefix):
        text = text[len(prefix):]
    text = text.replace(f" (sample {sample})", "")
    hint = (f"--q-guess with nq = {chain.nq} values, in the order of the configuration names "
            "that 'noc info' prints")
    text = text.replace("give a q_guess", f"give {hint}").replace(
        "give q_guess", f"give {hint}")
    if isinstance(exc, noc.NotConverged) and "--q-guess" not in text:
        text += f"; to start from another assembly, give {hint}"
    k = offset + (sample or 0)
    if isinstance(exc, noc.ModeChange):
        exc.t = float(traj.t[k])
    return UsageError(f"{traj.where(k)}: {text}")


def assembly_line(chain: noc.ClosedChain, q: np.ndarray, t0: float | None,
                  q_guess: np.ndarray | None = None) -> str:
    """One line naming the assembly mode used: its signature and the passive coordinates.

    ``t0`` is the time of the first sample, or None for a pose (``noc info``).

    The signature is the sign of det Phi_u (:func:`noc.model.tracking.signature`); the mode
    is the reference pose's without ``--q-guess`` (and the line says if the reference pose
    had to be projected onto the closures), else the one ``--q-guess`` is in.
    """
    names = configuration_names(chain.model)
    active = set(int(i) for i in np.atleast_1d(chain.idx_qa))
    passive = [f"{n} = {q[i]:.6g}" for i, n in enumerate(names) if i not in active]
    sign = {1: "+", -1: "-"}.get(mode_of(chain, q), "0")
    origin = "the reference pose's" if q_guess is None else "--q-guess's"
    if q_guess is None and chain.nc:
        moved = chain.reference_start.moved
        if moved > 0.0:
            origin += f", projected onto the closures (moved {moved:.3g} [m, rad])"
    where = "" if t0 is None else f" at the first sample (t = {t0:.6g} s)"
    return (f"assembly mode {sign} ({origin}){where}: "
            + (", ".join(passive) if passive else "no passive coordinates"))


def near_singular(caught: list[warnings.WarningMessage], offset: int, near: list[int]) -> None:
    """Collect the samples of the NearSingularity warnings caught into ``near``.

    Their indices are offset by the chunk's start; any other warning is warned again.
    """
    for w in caught:
        if isinstance(w.message, noc.NearSingularity):
            near += [offset + k for k in w.message.samples]
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def near_line(near: list[int], traj: Trajectory) -> str:
    """The one warning naming the samples near a parallel singularity."""
    return (f"{len(near)} sample(s) near a parallel singularity (condition number of Phi_u "
            f"above {NEAR_SINGULAR:g}), from {traj.where(near[0])} to {traj.where(near[-1])}: "
            "the forces there are sensitive to errors")


def compute(chain: noc.ClosedChain, traj: Trajectory, q_guess: np.ndarray | None,
            write: Callable[[np.ndarray], None], progress: Callable[[int], None],
            peaks: _Peaks, index: np.ndarray, friction: noc.Friction | None = None,
            extra: Callable[[slice, np.ndarray | None], np.ndarray] | None = None
            ) -> tuple[noc.InverseDynamicsResult | None, np.ndarray]:
    """The forces chunk by chunk; returns the states at the checked samples and the first q.

    Each chunk is one call of :func:`noc.inverse_dynamics_result` (with ``friction``); the
    first chunk starts from ``q_guess`` (or the reference pose) and each later one from the
    previous chunk's last configuration (the API's continuation along a batch, carried over the
    chunks). ``extra(chunk, guess)`` gives further columns of the chunk's rows (e.g. the
    forces' standard deviations of an identified model).
    """
    n, guess, first = len(traj.t), q_guess, None
    kept: dict[str, list[np.ndarray]] = {k: [] for k in ("tau_a", "q", "dq", "ddq", "lam")}
    for start in range(0, n, CHUNK):
        sl = slice(start, min(start + CHUNK, n))
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", noc.NearSingularity)
                res = noc.inverse_dynamics_result(chain, traj.qa[sl], traj.dqa[sl],
                                                  traj.ddqa[sl], q_guess=guess,
                                                  friction=friction)
            more = () if extra is None else (extra(sl, guess),)
        except noc.NocError as exc:
            raise located(exc, traj, start, chain) from None
        near_singular(caught, start, peaks.near)
        if not np.all(np.isfinite(res.tau_a)):
            k = start + int(np.argmax(~np.all(np.isfinite(res.tau_a), axis=1)))
            raise UsageError(f"{traj.where(k)}: the forces are not finite; check the "
                             "trajectory and the robot")
        if first is None:
            first = res.q[0].copy()
        write(np.column_stack([traj.t[sl], res.tau_a, *more]))
        peaks.add(start, res.tau_a, traj.dqa[sl])
        here = index[(index >= sl.start) & (index < sl.stop)] - start
        for key, value in (("tau_a", res.tau_a), ("q", res.q), ("dq", res.dq),
                           ("ddq", res.ddq), ("lam", res.closure_forces)):
            kept[key].append(value[here])
        guess = res.q[-1]  # the motion continues in its mode over the chunks
        progress(sl.stop - sl.start)
    if not len(index):
        return None, first
    joined = {k: np.concatenate(v) for k, v in kept.items()}
    return noc.InverseDynamicsResult(joined["tau_a"], joined["q"], joined["dq"], joined["ddq"],
                                     joined["lam"], chain), first


def run(args: argparse.Namespace) -> None:
    """Run ``noc inverse-dynamics``."""
    out = check_writable(args.output, args.force, stdout=True)
    check_distinct({**inputs(args), "--trajectory": args.trajectory}, {"--output": out})
    report = sys.stderr if str(out) == STDOUT else sys.stdout
    if args.model is not None:
        check_distinct({"--model": args.model}, {"--output": out})
    chain = load_robot(args)
    q_guess = parse_q_guess(args.q_guess, chain)
    model = None if args.model is None else read_model(args.model, chain)
    nominal, friction, extra = chain, None, None
    if model is not None:
        chain, friction = model.chain(nominal), model.friction

        def extra(sl: slice, guess: np.ndarray | None) -> np.ndarray:
            return model.std(nominal, traj.qa[sl], traj.dqa[sl], traj.ddqa[sl], guess)
    per_sample = BYTES_PER_SAMPLE * max(1, chain.na)
    traj = read_trajectory(args.trajectory, chain.actuated,  # refused before it is read
                           before=lambda rows: check_memory(rows, per_sample, "samples"))
    n = len(traj.t)
    check_memory(n, per_sample, "samples")
    joints = list(chain.actuated)
    units = [joint_unit(chain.model, a) for a in joints]
    efforts, speeds = file_limits(chain, args.urdf, args.mjcf)
    peaks = _Peaks(chain.na, [efforts.get(a) for a in joints], [speeds.get(a) for a in joints])
    index = np.array([], dtype=int) if args.no_check else _checks.check_indices(n)
    progress = Progress(n, "inverse dynamics", not args.quiet, always=n >= LONG_RUN)
    try:
        header = ["t", *(f"tau_{a}" for a in joints)]
        if model is not None:
            header += [f"tau_{a}_std" for a in joints]
        with csv_rows(out, header, overwrite=args.force) as rows:
            checked, first = compute(chain, traj, q_guess, rows.write, progress, peaks, index,
                                     friction, extra)
    finally:
        progress.close()
    print(assembly_line(chain, first, traj.t[0], q_guess), file=report)
    print(f"{n} samples over {traj.t[-1] - traj.t[0]:g} s; peak |tau|: "
          + ", ".join(f"{a} {p:.6g} {u}" for a, p, u in zip(joints, peaks.tau, units,
                                                             strict=True)), file=report)
    failed = []
    if checked is not None:
        checks = _checks.run_checks(chain, checked, traj.qa[index], traj.dqa[index],
                                    traj.ddqa[index], index, friction)
        print("\n".join(_checks.table(checks, len(index), n)), file=report)
        failed = [c for c in checks if not c.passed]
    else:
        print("checks: not run (--no-check)", file=report)
    print(f"wrote {'the standard output' if str(out) == STDOUT else short(out)}", file=report)
    if model is not None:
        print(f"model {short(args.model)}: the consistent set of {model.identification.base.rank}"
              " base parameters" + (", friction" if friction is not None else "")
              + "; tau_<joint>_std from its covariance", file=report)
    for text in peaks.warnings(joints, units, traj):
        warn(args.command, text)
    if peaks.near:
        warn(args.command, near_line(peaks.near, traj))
    if model is not None:
        beyond = model.identification.extrapolation(
            traj.qa, traj.dqa, traj.ddqa,
            [speed_unit(chain.model, a).split("/")[0] for a in joints])
        if beyond:
            warn(args.command, "extrapolation: the motion leaves the range the model was "
                 f"identified on: {'; '.join(beyond)}; its forces there rest on what the data "
                 "barely excited (identify on a motion that covers this one)")
    if failed:
        names = "; ".join(f"{c.text} ({c.residual:.2e} > {c.threshold:.1e}, worst at "
                          f"{traj.where(c.worst)})" for c in failed)
        raise CheckFailed(f"{len(failed)} check(s) FAILED: {names}; the forces are not "
                          "trustworthy (use --debug to investigate, --no-check to skip the "
                          "checks)")
