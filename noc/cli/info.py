"""``noc info``: the robot's degrees of freedom, closures, actuators, coordinates and mass.

It also says whether the file's own pose (its zero pose, ``pinocchio.neutral``) closed the
loops: if not, the residual of each closure there and how far closing it (the loaders'
assembly, :func:`noc.assemble`) moved the joints, computed here from the public API; and the
assembly mode of the reference pose (its signature, the sign of det Phi_u, and its passive
coordinates), or with ``--q-guess`` the configuration completed in that guess's mode.
It lists the idle coordinates (spins the closures leave free with the actuators locked,
:mod:`noc.model.idle`) with their joints, and says whether the robot is redundantly actuated.
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

import noc

from ._common import (
    add_robot,
    configuration_names,
    joint_unit,
    load_robot,
    parse_q_guess,
    rank,
)
from .inverse_dynamics import assembly_line

__all__ = ["idle_lines", "open_pose_lines", "register", "run"]


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command's parser."""
    p = sub.add_parser("info", help="the robot's degrees of freedom, closures, actuated "
                       "joints, configuration names and mass")
    add_robot(p)
    p.set_defaults(func=run)
    return p


def open_pose_lines(chain: noc.ClosedChain) -> list[str]:
    """What closing the file's pose did: nothing, or the residuals and the largest move."""
    model = chain.model
    q_file = pin.neutral(model)
    if not chain.nc:
        return ["the file's pose: no closures to close"]
    r_ref = float(np.linalg.norm(chain.residual(chain.q_reference)))
    if r_ref > chain.tol:  # the file's own reference pose (an MJCF keyframe), kept as given
        return [f"the reference pose does not close the loops (residual {r_ref:.3g} [m, "
                f"rad]): it is projected onto the closures when used, moving the joints by "
                f"{chain.reference_start.moved:.3g} [m, rad]"]
    r = chain.residual(q_file)
    if float(np.linalg.norm(r)) <= chain.tol:
        return [f"the file's pose closes the loops (residual {np.linalg.norm(r):.3g} [m, rad])"]
    lines = ["the file's pose does not close the loops; closure residuals there [m, rad]:"]
    for k, (c, rows) in enumerate(zip(chain.closures, chain.closure_rows, strict=True)):
        lines.append(f"  {k + 1:3d}  {c.frame1} -- {c.frame2}: {np.linalg.norm(r[rows]):.3g}")
    move = pin.difference(model, q_file, chain.q_reference)
    names = chain.velocity_names
    j = int(np.argmax(np.abs(move)))
    unit = "m" if joint_unit(model, names[j].split("[")[0]) == "N" else "rad"
    lines.append(f"closing it moved the joints by up to {abs(move[j]):.6g} {unit} "
                 f"({names[j]}); the reference pose below is the closed one")
    return lines


def idle_lines(chain: noc.ClosedChain) -> list[str]:
    """The idle coordinates with their joints, and the redundancy of the actuation."""
    lines = []
    idle = chain.idle
    if idle:
        lines.append(f"idle coordinates: {len(idle)} (free spins with no force on them; their "
                     "velocity is zero unless given)")
        for k, c in enumerate(idle):
            lines.append(f"  {k + 1:3d}  {c.name} (joints {', '.join(c.joints)})")
    k = chain.internal_forces
    if k:
        lines.append(f"redundantly actuated: {k} internal-force direction(s) (the least-norm "
                     "actuator forces are reported)")
    return lines


def run(args: argparse.Namespace) -> None:
    """Run ``noc info``."""
    chain = load_robot(args)
    model, q = chain.model, chain.q_reference
    r, P = chain.residual(q), noc.Phi(chain, q)
    k = rank(P)
    print(f"robot: {args.urdf or args.mjcf}" + (f" with {args.closures}" if args.closures
                                                 else ""))
    print(f"coordinates: nq = {chain.nq}, nv = {chain.nv}; {model.njoints - 1} joints")
    print(f"degrees of freedom at the reference pose: {chain.nv - k} (nv {chain.nv} - rank "
          f"{k} of the {chain.nc} closure rows)")
    for line in idle_lines(chain):
        print(line)
    for line in open_pose_lines(chain):
        print(line)
    print(f"reference pose: closure residual {np.linalg.norm(r):.3g} [m, rad]")
    print(f"closures: {len(chain.closures)}")
    for i, (c, rows) in enumerate(zip(chain.closures, chain.closure_rows, strict=True)):
        names = [n.split(" ", 1)[1] for n in chain.closure_row_names[rows]]
        print(f"  {i + 1:3d}  {c.kind:5s}  {c.frame1} -- {c.frame2}: {c.size} rows, rank "
              f"{rank(P[rows])} ({', '.join(names)})")
    units = [joint_unit(model, a) for a in chain.actuated]
    print(f"actuated joints: {chain.na}")
    for a, unit in zip(chain.actuated, units, strict=True):
        print(f"       {a} [{unit}]")
    print(f"configuration (--q-guess order, nq = {chain.nq}), at the reference pose:")
    for name, value in zip(configuration_names(model), q, strict=True):
        print(f"       {name} = {value:.10g}")
    guess = parse_q_guess(args.q_guess, chain)
    closed = (chain.reference_start.q if guess is None
              else chain.complete(chain.qa_of(guess), guess))
    print(assembly_line(chain, closed, None, guess))
    if guess is not None:
        print("configuration in --q-guess's mode, at its actuated coordinates:")
        for name, value in zip(configuration_names(model), closed, strict=True):
            print(f"       {name} = {value:.10g}")
    moving = sum(float(model.inertias[j].mass) for j in range(1, model.njoints))
    fixed = float(model.inertias[0].mass)
    print(f"total mass: {moving:.6g} kg moving" + (f", {fixed:.6g} kg fixed to the base"
                                                   if fixed > 0.0 else ""))
