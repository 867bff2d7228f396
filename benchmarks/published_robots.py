"""The results table of docs/published-robots.md: which robots load, and their largest error
against Pinocchio's ``constraintDynamics``.

Run from the repository's top folder with the collection's ``robots/`` folder named:
``NOC_EXAMPLE_PARALLEL_ROBOTS=path/to/robots python benchmarks/published_robots.py``. It does
what ``tests/noc/published/test_example_parallel_robots.py`` does (the same motion, the same
reference, ``tests/noc/published/_reference.py``) for the published robots and for our own
mechanisms, and prints one Markdown row per robot with the commit of the noc code measured.
Not part of the test suite: it asserts nothing.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "noc" / "published"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _files import MECHANISMS, independent, load  # noqa: E402
from _reference import ReferenceUnavailable, check_inverse_dynamics  # noqa: E402
from closure_kinds import commit  # noqa: E402
from test_example_parallel_robots import motion as published_motion  # noqa: E402
from test_mechanisms import AMPLITUDE as OWN_AMPLITUDE  # noqa: E402
from test_mechanisms import motion as own_motion  # noqa: E402

import noc  # noqa: E402

ROBOTS = ("5bar_linkage", "5bar_linkage_iso3d", "5bar_linkage_iso6d", "robot_delta",
          "cassie_like", "digit_like", "disney_like", "wl16_like", "kangaroo_like")
OWN = ("delta", "knee", "fivebar3", "fourbar_open", "fourbar_unreachable")


def row(name: str, folder: Path, own: bool = False) -> str:
    """One Markdown row: the robot, whether it loads, its largest error and verdict."""
    try:
        chain = load(folder)
    except noc.NocError as exc:
        return f"| `{name}` | no: `{type(exc).__name__}`: {str(exc)[:120]} | - |"
    model, closures, motors = independent(folder)
    try:
        qa, dqa, ddqa = (own_motion(name, chain, OWN_AMPLITUDE.get(name, 0.05)) if own
                         else published_motion(chain, name))
        res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
        check = check_inverse_dynamics(model, closures, motors, res.q, res.dq, res.ddq,
                                       res.tau_a, ddqa)
    except (noc.NocError, ReferenceUnavailable) as exc:
        return f"| `{name}` | yes | `{type(exc).__name__}`: {str(exc)[:120]} |"
    verdict = "pass" if check.ok() else "FAIL: " + "; ".join(check.failures())
    return f"| `{name}` | yes | {check.max_error():.1e} ({verdict}) |"


def main() -> int:
    root = os.environ.get("NOC_EXAMPLE_PARALLEL_ROBOTS")
    print(f"noc at commit {commit()}\n\n| robot | loads | max error vs constraintDynamics |\n"
          "| --- | --- | --- |")
    if root:
        for name in ROBOTS:
            print(row(name, Path(root) / name))
    else:
        print("(NOC_EXAMPLE_PARALLEL_ROBOTS is not set: the published robots are left out)")
    for name in OWN:
        print(row(name, MECHANISMS / name, own=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
