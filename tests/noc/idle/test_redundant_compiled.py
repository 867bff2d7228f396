"""Redundant actuation on the compiled kernel (issue 26, hybrid): both paths and a judge.

The planar five-bar of tests/fivebar.py with ``elbow1`` actuated too (2 degrees of freedom, 3
actuators: test_redundant_actuation.py) and the three-motor five-bar of
tests/noc/fixtures/mechanisms/fivebar3 run ``noc.inverse_dynamics`` on the kernel: the
completion on the kernel of the driven view, the least (weighted) norm forces on the chain's.
They equal the Python path to 1e-10 relative (a spy asserts the kernel did not hand back),
and drive Pinocchio's constraintDynamics to the prescribed motion. An inconsistent qa, dqa or
ddqa is handed back and refused by the Python path with its message; a kernel 1e-9 off is
caught by NOC_KERNEL=compare.
"""

import sys
from pathlib import Path

import fivebar
import numpy as np
import pytest
from test_idle_compiled import both

import noc
from noc.compiled import hybrid as compiled_hybrid
from noc.compiled import loader

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "kernel"))
from both_paths import (  # noqa: E402
    close,
    judged_by_constraint_dynamics,
    needs_kernel,
    planted_off_is_caught,
)

MECHANISMS = Path(__file__).resolve().parents[1] / "fixtures" / "mechanisms"
QA = np.array([-1.2, -2.0])
T = np.linspace(0.0, 1.0, 9)


def _fivebar(actuated):
    m = fivebar.model("point")
    q = fivebar.configuration(m, QA)
    return noc.ClosedChain(m, noc.find_closures(m), actuated, q_reference=q)


def _consistent(red, two, qa2, dqa2, ddqa2):
    """The redundant chain's motion from the same motion of the non-redundant one."""
    r = noc.inverse_dynamics_result(two, qa2, dqa2, ddqa2)
    extra = [a for a in red.actuated if a not in two.actuated]
    cols = []
    for name in extra:
        j = two.model.joints[two.model.getJointId(name)]
        cols.append((r.q[:, j.idx_q], r.dq[:, j.idx_v], r.ddq[:, j.idx_v]))
    order = list(two.actuated) + extra
    perm = [order.index(a) for a in red.actuated]
    out = []
    for i, x in enumerate((qa2, dqa2, ddqa2)):
        full = np.column_stack([x] + [c[i] for c in cols])
        out.append(full[:, perm])
    return tuple(out)


def _fivebar_motion():
    red, two = _fivebar(["crank1", "crank2", "elbow1"]), _fivebar(fivebar.ACTUATED)
    qa2 = QA + 0.3 * np.column_stack([np.sin(T), np.sin(2 * T)])
    dqa2 = 0.3 * np.column_stack([np.cos(T), 2 * np.cos(2 * T)])
    ddqa2 = -0.3 * np.column_stack([np.sin(T), 4 * np.sin(2 * T)])
    return red, _consistent(red, two, qa2, dqa2, ddqa2)


def _fivebar3_motion():
    folder = MECHANISMS / "fivebar3"
    red = noc.chain_from_urdf(str(folder / "robot.urdf"), closures=str(folder / "robot.yaml"))
    red.dof  # noqa: B018 (counts the mobility)
    drivers = [red.actuated[k] for k in red._idle.drivers]
    two = noc.ClosedChain(red.model, red.closures, drivers, q_reference=red.q_reference)
    qa0 = two.qa_of(two.q_reference)
    qa2 = qa0 + 0.05 * np.column_stack([np.sin(T), np.sin(2 * T)])
    dqa2 = 0.05 * np.column_stack([np.cos(T), 2 * np.cos(2 * T)])
    ddqa2 = -0.05 * np.column_stack([np.sin(T), 4 * np.sin(2 * T)])
    return red, _consistent(red, two, qa2, dqa2, ddqa2)


CASES = {"fivebar": _fivebar_motion, "fivebar3": _fivebar3_motion}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    red, motion = CASES[request.param]()
    red.dof  # noqa: B018
    assert red.internal_forces == 1 and not red.idle
    return red, motion


@needs_kernel
@pytest.mark.parametrize("guessed", [False, True])
def test_a_motion_is_the_python_result(monkeypatch, case, guessed):
    red, (qa, dqa, ddqa) = case
    kw = {"q_guess": red.q_reference} if guessed else {}
    py, cc = both(monkeypatch, red, qa, dqa, ddqa, **kw)
    assert py.shape == cc.shape == qa.shape
    assert close(py, cc), np.abs(py - cc).max()
    py1, cc1 = both(monkeypatch, red, qa[4], dqa[4], ddqa[4], **kw)
    assert py1.shape == cc1.shape == (red.na,) and close(py1, cc1)


@needs_kernel
def test_weighted_forces_are_the_python_result(monkeypatch, case):
    red, (qa, dqa, ddqa) = case
    weights = np.array([1.0, 4.0, 0.5])
    py, cc = both(monkeypatch, red, qa, dqa, ddqa, actuator_weights=weights)
    assert close(py, cc), np.abs(py - cc).max()
    plain = both(monkeypatch, red, qa, dqa, ddqa)[1]
    assert np.abs(cc - plain).max() > 1e-6 * np.abs(plain).max()  # the weights do act
    # the same motion: the two differ by internal forces only, which do no work
    assert np.allclose(np.einsum("ij,ij->i", cc, dqa), np.einsum("ij,ij->i", plain, dqa),
                       rtol=1e-9, atol=1e-12)


@needs_kernel
def test_compiled_forces_drive_constraint_dynamics(monkeypatch, case):
    red, (qa, dqa, ddqa) = case
    tau, check = judged_by_constraint_dynamics(monkeypatch, red, (qa, dqa, ddqa))
    assert check.ok(1e-9)
    assert not noc.check_constraint_dynamics(red, qa, dqa, ddqa, tau_a=tau * (1 + 1e-6)).ok(1e-9)


@needs_kernel
@pytest.mark.parametrize("what", ["qa", "dqa", "ddqa"])
def test_inconsistent_inputs_give_the_python_error(monkeypatch, case, what):
    red, motion = case
    qa, dqa, ddqa = (x.copy() for x in motion)
    {"qa": qa, "dqa": dqa, "ddqa": ddqa}[what][5, 2] += 1e-3
    errors = {}
    for path in ("python", "compiled", "compare"):
        monkeypatch.setenv("NOC_KERNEL", path)
        with pytest.raises(noc.InconsistentActuation) as info:
            noc.inverse_dynamics(red, qa, dqa, ddqa)
        errors[path] = (info.value.what, info.value.sample, str(info.value))
    assert errors["python"] == errors["compiled"] == errors["compare"]
    assert errors["python"][:2] == (what, 5)


@needs_kernel
def test_compare_mode_catches_a_planted_wrong_kernel(monkeypatch, case):
    red, (qa, dqa, ddqa) = case
    planted_off_is_caught(
        monkeypatch, red, lambda module, c: compiled_hybrid.redundant_kernels_of(module, c)[0],
        "redundant", lambda: noc.inverse_dynamics(red, qa, dqa, ddqa),
        lambda: noc.inverse_dynamics(red, qa[2], dqa[2], ddqa[2], actuator_weights=np.ones(3)),
        match="tau_a differs", afresh=False)


@needs_kernel
def test_the_kernel_refuses_wrong_calls_without_crashing(monkeypatch, case):
    red, (qa, dqa, ddqa) = case
    module = loader._load()[0]
    kernel, view = compiled_hybrid.redundant_kernels_of(module, red)
    q0 = red.reference_start.q
    with pytest.raises((ValueError, TypeError)):
        kernel.redundant_motion(view, q0, qa, dqa[:3], ddqa, np.ones(3), True)
    with pytest.raises((ValueError, TypeError)):
        kernel.redundant_motion(view, q0, qa, dqa, ddqa, np.ones(2), True)
    with pytest.raises((ValueError, TypeError)):  # the views swapped: sizes differ
        view.redundant_motion(kernel, q0, qa, dqa, ddqa, np.ones(3), True)
    for drivers in ([0.0, 7.0], [1.0, 1.0]):
        with pytest.raises((ValueError, TypeError)):
            kernel.set_redundant(np.array(drivers), 2)
    # a refused call changed nothing: the kernel still gives the Python path's forces
    tau = kernel.redundant_motion(view, q0, qa, dqa, ddqa, np.ones(3), True)
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert close(noc.inverse_dynamics(red, qa, dqa, ddqa), tau)
