"""The published robots: Gepetto's example-parallel-robots, opt in.

Set ``NOC_EXAMPLE_PARALLEL_ROBOTS`` to the ``robots/`` folder of that collection (see this
folder's README.md; the files are not committed here). Each robot of issue 24 must load
unchanged, with no options, by ``noc.chain_from_urdf(urdf, closures=yaml)``; a smooth motion
of its motors about the reference pose (20 samples; from it inward where the reference pose
lies at the end of the motors' workspace, ``_files.inward_motion``) gives actuator forces through
``noc.inverse_dynamics_result`` that Pinocchio's ``constraintDynamics``, on the tree and
closures that Pinocchio and PyYAML read from the same files, turns back into the same motion
(``_reference.py``, 1e-9 relative). ``kangaroo_like``, which no pose closes, is refused with a
``noc.NocError`` that names the closures left open.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import yaml
from _files import independent, inward_motion, load, smooth_motion
from _reference import check_inverse_dynamics

import noc

VARIABLE = "NOC_EXAMPLE_PARALLEL_ROBOTS"

#: robot -> what it exercises (counted by Pinocchio: docs/published-robots.md)
ROBOTS = {
    "5bar_linkage": "a weld closing a planar five-bar through a spinning line: 1 idle spin",
    "5bar_linkage_iso3d": "a point closure, fully actuated",
    "5bar_linkage_iso6d": "a weld, fully actuated",
    "robot_delta": "three welds, 3 idle spins",
    "cassie_like": "two welds, 2 idle spins",
    "digit_like": "three welds, 3 idle spins",
    "disney_like": "three welds, 3 idle spins",
    "wl16_like": "five welds, 6 idle spins (one without inertia), a file pose that does not "
                 "close with the motors at zero",
}
REFUSED = "kangaroo_like"

#: the motors' amplitude about the reference pose [rad or m], and the samples
AMPLITUDE, SAMPLES = 0.02, 20
#: robot -> its smaller amplitude where 0.02 leaves its workspace: wl16_like's reference pose
#: (the closed pose closest to the file's, whose motors' pose does not close) lies at a fold of
#: its motors' workspace, two of whose folds meet there; a motion of 0.02 inward from it
#: reaches one between samples 2 and 3 (a parallel singularity: the foot gains a motion with
#: every motor locked; test_wl16_like_at_0_02_leaves_its_workspace); disney_like's motion of
#: 0.02 about its reference reaches a fold at sample 14
SMALLER = {"wl16_like": 0.0005, "disney_like": 0.01}
#: robots whose reference pose lies at the end of their motors' workspace: they move inward
INWARD = {"wl16_like"}


def motion(chain: noc.ClosedChain, name: str, amplitude: float | None = None):
    """The robot's test motion: qa, dqa, ddqa, each (SAMPLES, na)."""
    amplitude = SMALLER.get(name, AMPLITUDE) if amplitude is None else amplitude
    if name in INWARD:
        return inward_motion(chain, SAMPLES, amplitude)
    return smooth_motion(chain.qa_of(chain.q_reference), SAMPLES, amplitude)


def folder(name: str) -> Path:
    """The robot's folder in the collection, or skip (variable unset) / fail (folder missing)."""
    root = os.environ.get(VARIABLE)
    if not root:
        pytest.skip(f"set {VARIABLE} to the robots/ folder of Gepetto's example-parallel-robots "
                    "to run these tests (tests/noc/published/README.md says how)")
    path = Path(root) / name
    for file in ("robot.urdf", "robot.yaml"):
        if not (path / file).is_file():
            pytest.fail(f"{VARIABLE}={root}: {path / file} is missing; point the variable at "
                        "the collection's robots/ folder (it holds one folder per robot)",
                        pytrace=False)
    return path


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_it_loads_unchanged_and_its_inverse_dynamics_is_pinocchios(name):
    path = folder(name)
    chain = load(path)
    model, closures, motors = independent(path)
    assert list(chain.actuated) == motors
    assert list(chain.model.names) == list(model.names) and chain.model.nq == model.nq
    qa, dqa, ddqa = motion(chain, name)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    check = check_inverse_dynamics(model, closures, motors, res.q, res.dq, res.ddq, res.tau_a,
                                   ddqa)
    assert check.failures() == [], name


def test_wl16_like_at_0_02_leaves_its_workspace():
    """wl16_like's motion of amplitude 0.02 inward from its reference pose leaves the
    workspace between samples 2 and 3: the loops close only part of the way, where the
    smallest of Phi_u's nu - ni singular values falls to zero (a fold, not a solver's stall),
    a parallel singularity, a true limit of its actuated coordinates. The refusal says so,
    in one line, naming the sample."""
    chain = load(folder("wl16_like"))
    qa, dqa, ddqa = motion(chain, "wl16_like", AMPLITUDE)
    with pytest.raises(noc.NotConverged) as info:
        noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    message = str(info.value)
    assert info.value.sample == 3 and message.startswith("sample 3: ") and "\n" not in message
    assert "leaves the workspace" in message and "limit of the mechanism" in message


def test_kangaroo_like_is_refused_naming_the_open_closures():
    path = folder(REFUSED)
    frames = {f for pair in yaml.safe_load((path / "robot.yaml").read_text())["closed_loop"]
              for f in pair}
    with pytest.raises(noc.NocError) as info:
        load(path)
    message = str(info.value)
    assert "\n" not in message
    named = {f for f in frames if f in message}
    assert named, f"no closure named in: {message}"
