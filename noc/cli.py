"""The ``noc`` command line: the NOC dynamics of any robot given as files.

::

    noc info ROBOT
    noc inverse-dynamics ROBOT --trajectory motion.csv --output forces.csv [--force]

    ROBOT:  --urdf FILE [--closures FILE.yaml] [--onshape-kind point|frame] [--actuated J,J]
         |  --mjcf FILE [--actuated J,J]

The loaders are :func:`noc.chain_from_urdf` (closures from the YAML closure file, else from the
frame names) and :func:`noc.chain_from_mjcf`. A trajectory CSV has a header and the columns
``t`` [s] and one per actuated joint, named after the joint [m or rad], and optionally all of
``d<joint>`` and ``dd<joint>`` (the first and second derivatives); without them the
derivatives come from a quintic interpolating spline (``scipy.interpolate.make_interp_spline``,
k = 5, at least 6 samples). The output CSV has ``t`` and ``tau_<joint>`` for each actuated
joint: the force [N] of a prismatic joint or the torque [N m] of a revolute one.

Errors are one line on stderr, ``noc <command>: error: ...``, exit status 2 (``--debug``
shows the traceback). An existing output is replaced only with ``--force``, an output is never
one of the inputs, and outputs are written to a temporary file beside the target and renamed.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import os
import re
import stat
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.interpolate import make_interp_spline

from .assembly import residual_and_jacobian
from .chain import ClosedChain
from .dynamics import inverse_dynamics
from .errors import NocError, one_line
from .loaders import chain_from_mjcf, chain_from_urdf

__all__ = ["UsageError", "get_argument_parser", "joint_unit", "main"]

#: The most rows of a trajectory CSV, and its largest size [bytes].
MAX_SAMPLES = 10_000_000
MAX_CSV_BYTES = 2_000_000_000

_NUMBER = re.compile(r"[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?)")


class UsageError(NocError, ValueError):
    """A bad command line or input file of the ``noc`` command (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line with a hint to ``--help``."""

    def error(self, message: str):  # noqa: D102 (argparse's hook)
        raise UsageError(f"{message} (see {self.prog} --help)")


def _add_robot(p: argparse.ArgumentParser) -> None:
    """The options that name the robot, and --debug."""
    g = p.add_argument_group("robot (one of --urdf, --mjcf)")
    g.add_argument("--urdf", metavar="FILE", help="the robot's URDF")
    g.add_argument("--closures", metavar="FILE.yaml",
                   help="with --urdf: a closure file in the example-parallel-robots format "
                        "(closed_loop, type, name_mot); without it the closures come from the "
                        "frame names loop_<id>_<kind>_1/_2 or closing_<name>_1/_2")
    g.add_argument("--onshape-kind", choices=("point", "frame"), default="point",
                   help="with --urdf: the kind of the onshape-to-robot closing_ pairs "
                        "(default point)")
    g.add_argument("--mjcf", metavar="FILE", help="the robot's MJCF (MuJoCo XML)")
    g.add_argument("--actuated", metavar="J1,J2,...",
                   help="the actuated joints, comma-separated (default: the closure file's "
                        "name_mot, or the MJCF's <actuator> joints)")
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                   help="show the traceback on errors")


def get_argument_parser() -> argparse.ArgumentParser:
    """The parser of the ``noc`` command."""
    parser = _Parser(prog="noc", description="Closed-chain dynamics of any robot by the "
                     "Natural Orthogonal Complement, on Pinocchio.")
    parser.add_argument("--debug", action="store_true", help="show the traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    info = sub.add_parser("info", help="the robot's degrees of freedom, closures, actuated "
                          "joints and mass")
    _add_robot(info)
    info.set_defaults(func=_info)
    inv = sub.add_parser("inverse-dynamics", help="the actuator forces [N] and torques [N m] "
                         "of a motion of the actuated joints")
    _add_robot(inv)
    inv.add_argument("--trajectory", metavar="FILE.csv", required=True,
                     help="columns t [s] and one per actuated joint [m or rad], optionally "
                          "d<joint> and dd<joint> for all of them")
    inv.add_argument("--output", "-o", metavar="FILE.csv", required=True,
                     help="columns t and tau_<joint> [N or N m]")
    inv.add_argument("--force", action="store_true", help="replace an existing output")
    inv.set_defaults(func=_inverse_dynamics)
    return parser


# ------------------------------------------------------------------------------ the robot


def _inputs(args: argparse.Namespace) -> list[str]:
    return [f for f in (args.urdf, args.closures, args.mjcf) if f]


def load_robot(args: argparse.Namespace) -> ClosedChain:
    """The chain named by ``--urdf [--closures]`` or ``--mjcf``, with ``--actuated``.

    Raises:
        UsageError: neither or both of --urdf and --mjcf, --closures without --urdf, or an
            empty --actuated.
        NocError: as the loaders.
    """
    if bool(args.urdf) == bool(args.mjcf):
        raise UsageError("give the robot as --urdf FILE [--closures FILE.yaml] or as --mjcf "
                         f"FILE (see noc {args.command} --help)")
    actuated = None
    if args.actuated is not None:
        actuated = [a.strip() for a in args.actuated.split(",")]
        if not all(actuated):
            raise UsageError(f"--actuated {args.actuated!r}: give joint names separated by "
                             "commas")
    if args.mjcf and args.closures:
        raise UsageError("--closures is for a URDF; an MJCF holds its closures in <equality>")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if args.mjcf:
            chain = chain_from_mjcf(args.mjcf, actuated)
        else:
            chain = chain_from_urdf(args.urdf, actuated, closures=args.closures,
                                    onshape_kind=args.onshape_kind)
    for w in caught:
        print(f"noc {args.command}: warning: {' '.join(str(w.message).split())}",
              file=sys.stderr)
    return chain


def _rank(A: np.ndarray) -> int:
    """The numerical rank of A (singular values above 1e-9 of the largest, and of 1)."""
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > 1e-9 * max(float(s[0]), 1.0)))


def _info(args: argparse.Namespace) -> None:
    chain = load_robot(args)
    model, q = chain.model, chain.q_reference
    r, P = residual_and_jacobian(chain, q)
    rank = _rank(P)
    print(f"robot: {args.urdf or args.mjcf}" + (f" with {args.closures}" if args.closures
                                                 else ""))
    print(f"coordinates: nq = {chain.nq}, nv = {chain.nv}; {model.njoints - 1} joints")
    print(f"degrees of freedom at the reference pose: {chain.nv - rank} (nv {chain.nv} - rank "
          f"{rank} of the {chain.nc} closure rows)")
    print(f"reference pose: closure residual {np.linalg.norm(r):.3g} [m, rad]")
    print(f"closures: {len(chain.closures)}")
    for k, (c, rows) in enumerate(zip(chain.closures, chain.closure_rows, strict=True)):
        print(f"  {k + 1:3d}  {c.kind:5s}  {c.frame1} -- {c.frame2}: {c.size} rows, rank "
              f"{_rank(P[rows])}")
    units = [joint_unit(model, a) for a in chain.actuated]
    print(f"actuated joints: {chain.na}")
    for a, unit in zip(chain.actuated, units, strict=True):
        print(f"       {a} [{unit}]")
    moving = sum(float(model.inertias[j].mass) for j in range(1, model.njoints))
    fixed = float(model.inertias[0].mass)
    print(f"total mass: {moving:.6g} kg moving" + (f", {fixed:.6g} kg fixed to the base"
                                                   if fixed > 0.0 else ""))


# ------------------------------------------------------------------------------ files


def _number(raw: str, where: str) -> float:
    """A plain finite decimal of a CSV cell, else :class:`UsageError`."""
    text = raw.strip()
    if _NUMBER.fullmatch(text) is None:
        raise UsageError(f"{where}: {raw!r} is not a finite decimal number")
    return float(text)


def read_trajectory(path: str, joints: Sequence[str]
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The samples of a trajectory CSV: t (N,) [s] and qa, dqa, ddqa (N, na).

    Raises:
        UsageError: naming the file (and the row): unreadable, too large, no header, a
            missing or unknown column, a partial set of derivative columns, a row of the
            wrong length, a cell that is not a finite decimal, t not strictly increasing,
            fewer than 6 rows without derivative columns (or fewer than 1 with them), too
            many rows.
    """
    try:
        size = os.stat(path).st_size
        if size > MAX_CSV_BYTES:
            raise UsageError(f"{path}: {size} bytes; at most {MAX_CSV_BYTES} are accepted")
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise UsageError(f"{path}: cannot be read ({exc})") from None
    if not rows:
        raise UsageError(f"{path}: empty; the first line must name the columns t, "
                         f"{', '.join(joints)}")
    header = [h.strip() for h in rows[0]]
    deriv = [f"d{j}" for j in joints] + [f"dd{j}" for j in joints]
    known = ["t", *joints, *deriv]
    for h in header:
        if h not in known:
            raise UsageError(f"{path}: unknown column {h!r}; the columns are t, one per actuated "
                             f"joint ({', '.join(joints)}), and optionally all of "
                             f"{', '.join(deriv)}")
    if len(set(header)) != len(header):
        raise UsageError(f"{path}: a column is named twice in {header}")
    for h in ("t", *joints):
        if h not in header:
            raise UsageError(f"{path}: missing column {h!r}; the columns are t and one per "
                             f"actuated joint: {', '.join(joints)}")
    present = [d for d in deriv if d in header]
    if present and len(present) != len(deriv):
        missing = [d for d in deriv if d not in header]
        raise UsageError(f"{path}: derivative columns {', '.join(missing)} are missing; give "
                         "all of d<joint>, dd<joint> or none (then they come from a spline)")
    body = [row for row in rows[1:] if any(cell.strip() for cell in row)]
    if len(body) > MAX_SAMPLES:
        raise UsageError(f"{path}: {len(body)} rows; at most {MAX_SAMPLES} are accepted")
    data = np.empty((len(body), len(header)))
    for i, row in enumerate(body):
        if len(row) != len(header):
            raise UsageError(f"{path}: row {i + 1} has {len(row)} cells, the header "
                             f"{len(header)}")
        for k, cell in enumerate(row):
            data[i, k] = _number(cell, f"{path}: row {i + 1}, column {header[k]}")
    col = {h: data[:, k] for k, h in enumerate(header)}
    t = col["t"]
    need = 1 if present else 6
    if len(t) < need:
        raise UsageError(f"{path}: {len(t)} rows; at least {need} are needed"
                         + ("" if present else " for the quintic spline of the derivatives"))
    if np.any(np.diff(t) <= 0.0):
        i = int(np.argmax(np.diff(t) <= 0.0))
        raise UsageError(f"{path}: t must increase strictly; row {i + 2} has t = {t[i + 1]:g} "
                         f"after {t[i]:g}")
    qa = np.column_stack([col[j] for j in joints])
    if present:
        dqa = np.column_stack([col[f"d{j}"] for j in joints])
        ddqa = np.column_stack([col[f"dd{j}"] for j in joints])
    else:
        spline = make_interp_spline(t, qa, k=5)
        dqa, ddqa = spline.derivative(1)(t), spline.derivative(2)(t)
    if not (np.all(np.isfinite(dqa)) and np.all(np.isfinite(ddqa))):
        raise UsageError(f"{path}: the spline's derivatives are not finite; check t")
    return t, qa, dqa, ddqa


def check_output(output: str, inputs: Sequence[str], force: bool) -> Path:
    """The output path, refused if it is an input, not a regular file, or exists w/o force.

    Raises:
        UsageError: the output is one of ``inputs`` (links resolved), a directory, device or
            other non-regular file, or exists and ``force`` is False.
    """
    out = Path(output)
    for name in inputs:
        with contextlib.suppress(OSError):
            if os.path.realpath(name) == os.path.realpath(out) or (
                    out.exists() and os.path.samefile(name, out)):
                raise UsageError(f"--output {output} is an input ({name}); choose another file")
    if out.exists():
        if not stat.S_ISREG(out.stat().st_mode):
            raise UsageError(f"--output {output} is not a regular file (a directory or a "
                             "device); choose a file")
        if not force:
            raise UsageError(f"{output} exists; use --force to overwrite it, or choose another "
                             "output")
    if not out.resolve().parent.is_dir():
        raise UsageError(f"--output {output}: the folder {out.resolve().parent} does not exist")
    return out


def write_csv(out: Path, header: Sequence[str], data: np.ndarray, force: bool) -> None:
    """Write a CSV through a temporary file beside ``out``, renamed (or linked) into place.

    Without ``force`` the last step is an exclusive create (``os.link``), so an output that
    appeared meanwhile is not replaced.
    """
    target = Path(os.path.realpath(out)) if out.is_symlink() else out
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(header)
            writer.writerows([[repr(float(x)) for x in row] for row in data])
        if force:
            os.replace(tmp, target)
        else:
            try:
                os.link(tmp, target)
            except FileExistsError:
                raise UsageError(f"{out} exists; use --force to overwrite it") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def _inverse_dynamics(args: argparse.Namespace) -> None:
    out = check_output(args.output, [*_inputs(args), args.trajectory], args.force)
    chain = load_robot(args)
    t, qa, dqa, ddqa = read_trajectory(args.trajectory, chain.actuated)
    tau = inverse_dynamics(chain, qa, dqa, ddqa)
    if not np.all(np.isfinite(tau)):
        raise UsageError("the forces are not finite; check the trajectory and the robot")
    write_csv(out, ["t", *(f"tau_{a}" for a in chain.actuated)],
              np.column_stack([t, tau]), args.force)
    peak = np.abs(tau).max(axis=0)
    print(f"{len(t)} samples over {t[-1] - t[0]:g} s; peak |tau|: "
          + ", ".join(f"{a} {p:.6g}" for a, p in zip(chain.actuated, peak, strict=True)))
    print(f"wrote {out}")


# ------------------------------------------------------------------------------ main


def joint_unit(model: pin.Model, name: str) -> str:
    """``"N"`` for a joint that only translates, ``"N m"`` otherwise (its generalized force).

    Decided from the joint's motion subspace at the neutral configuration (the angular rows
    zero: a prismatic joint, whatever Pinocchio calls it, ``PZ`` or ``PrismaticUnaligned``).
    """
    joint = model.joints[model.getJointId(name)]
    data = joint.createData()
    joint.calc(data, pin.neutral(model))
    return "N" if not np.any(np.asarray(data.S)[3:]) else "N m"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``noc`` command; returns the exit status.

    0 on success, 2 on an error (one line on stderr; ``--debug`` raises it instead), 130 after
    Ctrl-C, 141 when the standard output was closed early (a pipe into ``head``).
    """
    parser = get_argument_parser()
    words = list(sys.argv[1:] if argv is None else argv)
    command = next((w for w in words if w in ("info", "inverse-dynamics")), None)
    prog = f"noc{' ' + command if command else ''}"
    try:
        args = parser.parse_args(words)
    except UsageError as exc:
        print(f"{prog}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    if args.command is None:
        parser.print_help()
        return 2
    try:
        args.func(args)
        sys.stdout.flush()
    except BrokenPipeError:  # the reader went away (e.g. | head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except (NocError, OSError) as exc:
        if getattr(args, "debug", False):
            raise
        text = str(exc) if isinstance(exc, NocError) else f"{exc.strerror or exc} " \
            f"({exc.filename or ''})"
        print(f"{prog}: error: {one_line(text)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    return 0
