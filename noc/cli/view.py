"""``noc view``: any closed chain in the Meshcat viewer, live or as a self-contained page.

The chain is drawn by :class:`noc.ChainViewer` (the file's visuals, else a skeleton) in the
configuration the command completed: the reference pose, or the one ``--q-guess`` is near,
or each sample of ``--trajectory`` (completed as ``noc inverse-dynamics`` does, the
continuation from ``--q-guess`` included), and the command prints one line naming that
configuration (the passive coordinates at the first sample). Without ``--html`` it serves
the live viewer on 127.0.0.1 (unless ``--host`` says otherwise), prints its address and waits
until Ctrl-C, SIGTERM or SIGHUP, then stops the server; with ``--html`` it writes a page that
opens offline and exits.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

import noc

from ._common import UsageError, add_robot, inputs, load_robot, parse_q_guess, warn
from ._trajectory import read_trajectory
from .inverse_dynamics import assembly_line, located, near_line, near_singular
from .output import check_distinct, check_writable, short
from .signals import terminate_as_interrupt

__all__ = ["LOOPBACK", "register", "run", "viewer_outputs"]

#: The default interface of the live viewer: this machine only.
LOOPBACK = "127.0.0.1"


def viewer_outputs(p: argparse.ArgumentParser, metavar: str, html_help: str) -> None:
    """Add the output options of a viewer command (``noc view``, ``psp3 view``).

    One group: ``--html``, ``--force`` (for it), ``--no-browser`` and ``--host`` (loopback
    by default).
    """
    out = p.add_argument_group("output")
    out.add_argument("--html", metavar=metavar, help=html_help)
    out.add_argument("--force", action="store_true", help="overwrite an existing --html file")
    out.add_argument("--no-browser", action="store_true",
                     help="live viewer: do not open a web browser, only print the URL")
    out.add_argument("--host", default=LOOPBACK, metavar="ADDRESS",
                     help="live viewer: the interface to listen on (default 127.0.0.1, this "
                          "machine only; 0.0.0.0 opens it to the network, with a warning)")


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the command's parser."""
    p = sub.add_parser("view", help="show the chain in a Meshcat viewer (browser), at its "
                       "pose or along a motion, live or as a self-contained HTML file")
    add_robot(p)
    p.add_argument("--trajectory", metavar="FILE.csv",
                   help="animate this motion (columns t and one per actuated joint, as for "
                        "inverse-dynamics)")
    viewer_outputs(p, "FILE.html", "write a self-contained HTML file (opens offline) and exit")
    p.set_defaults(func=run)
    return p


def _configurations(args: argparse.Namespace, chain: noc.ClosedChain
                    ) -> tuple[np.ndarray | None, np.ndarray, float]:
    """The times (or None) and configurations to show, (N, nq) or (nq,), and the first time."""
    q_guess = parse_q_guess(args.q_guess, chain)
    if args.trajectory is None:
        if q_guess is None:
            return None, chain.reference_start.q, 0.0
        return None, chain.complete(chain.qa_of(q_guess), q_guess), 0.0
    traj = read_trajectory(args.trajectory, chain.actuated)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", noc.NearSingularity)
            q = noc.inverse_dynamics_result(chain, traj.qa, traj.dqa, traj.ddqa,
                                            q_guess=q_guess).q
    except noc.NocError as exc:
        raise located(exc, traj, 0, chain) from None
    near: list[int] = []
    near_singular(caught, 0, near)
    if near:
        warn(args.command, near_line(near, traj))
    return traj.t, q, float(traj.t[0])


def run(args: argparse.Namespace) -> None:
    """Run ``noc view``: validate everything, then export or serve."""
    if args.force and args.html is None:
        raise UsageError("--force applies to --html (overwrite the output file)")
    if args.html is not None and args.host != LOOPBACK:
        raise UsageError("--host applies to the live viewer, not to --html")
    html = None
    if args.html is not None:
        if not args.html.lower().endswith((".html", ".htm")):
            raise UsageError(f"--html {short(args.html)}: the file must end in .html or .htm")
        html = check_writable(args.html, args.force)
        check_distinct({**inputs(args), "--trajectory": args.trajectory}, {"--html": html})
    chain = load_robot(args)
    t, q, t0 = _configurations(args, chain)
    print(assembly_line(chain, q if t is None else q[0], t0, parse_q_guess(args.q_guess, chain)))
    host = args.host.strip()
    if html is None and host not in (LOOPBACK, "localhost", "::1"):
        warn(args.command, f"the viewer listens on {short(host)}: anyone who can reach this "
             "machine on that interface can open it")
    source = args.urdf or args.mjcf
    with noc.ChainViewer(chain, source, host=host) as viewer:
        if t is None:
            viewer.display(q)
            what = "the pose above"
        else:
            frames = viewer.animate(t, q=q)
            what = f"{len(t)} samples over {t[-1] - t[0]:g} s, {frames} frames"
        if html is not None:
            viewer.export_html(html, overwrite=args.force)
            print(f"wrote {short(html)} ({what})")
            return
        with terminate_as_interrupt(KeyboardInterrupt):
            viewer.serve(what, browser=not args.no_browser)


