"""Idle coordinates on the compiled kernel (issue 26, hybrid): both paths, and independent judges.

The chains with idle spins (the five-bar with a ball-ended rod and the Delta-like robot of
idle_chains.py, the Delta and the knee of tests/noc/fixtures/mechanisms) run
``noc.inverse_dynamics`` on the kernel (``cpp/hybrid.cpp``): one sample, a motion, with and
without ``q_guess`` and ``dq_idle``, equal to the Python path to 1e-10 relative while a spy
asserts that the kernel did not hand the call back. The compiled forces are then judged by
Pinocchio's constraintDynamics, which shares no code with either path. Planted faults: a
kernel 1e-9 off is caught by NOC_KERNEL=compare, a kernel on masses 0.1 % off by the
comparison, and what the kernel hands back (a motion out of the workspace) gives the Python
path's error.
"""

import sys
from pathlib import Path

import idle_chains as ic
import numpy as np
import pinocchio as pin
import pytest

import noc
from noc.compiled import hybrid as compiled_hybrid
from noc.compiled import loader

MECHANISMS = Path(__file__).resolve().parents[1] / "fixtures" / "mechanisms"
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "published"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "kernel"))
import both_paths  # noqa: E402
from both_paths import (  # noqa: E402
    HYBRID,
    a_heavier_kernel_differs,
    agrees,
    both_of,
    close,
    judged_by_constraint_dynamics,
    needs_kernel,
    planted_off_is_caught,
    spied,
)


def _mechanism(name):
    folder = MECHANISMS / name
    return noc.chain_from_urdf(str(folder / "robot.urdf"), closures=str(folder / "robot.yaml"))


CHAINS = {
    "fivebar_rod": ic.fivebar_rod_chain,
    "delta_like": ic.delta_chain,
    "delta": lambda: _mechanism("delta"),
    "knee": lambda: _mechanism("knee"),
}


@pytest.fixture(scope="module", params=sorted(CHAINS))
def chain(request):
    c = CHAINS[request.param]()
    c.dof  # noqa: B018 (counts the mobility, as the first call of any function does)
    assert c.idle and not c.internal_forces
    return c


def motion(chain, n, amp=0.05):
    """A smooth motion of n samples about the reference, (n, na) each: qa_ref + amp sin(k t)
    for the actuator k = 1 ... na."""
    return both_paths.motion(chain, n, amp, w=np.arange(1, chain.na + 1))


#: tau by the Python path and by the compiled path (the kernel's hybrid entry, which must not
#: hand back)
both = both_of(noc.inverse_dynamics, HYBRID)


def constraint_dynamics(chain, q, dq, tau_a):
    """ddq of pin.constraintDynamics under S^T tau_a with the chain's closures."""
    from noc.verify import rigid_constraints

    model = chain.model
    cms, cds = rigid_constraints(chain)
    data = model.createData()
    pin.initConstraintDynamics(model, data, cms, cds)
    tau = np.zeros(chain.nv)
    tau[chain.idx_a] = tau_a
    settings = pin.ProximalSettings(1e-14, 1e-12, 1e-10, 100)
    return pin.constraintDynamics(model, data, q, dq, tau, cms, cds, settings)


@needs_kernel
@pytest.mark.parametrize("guessed", [False, True])
def test_one_sample_is_the_python_result(monkeypatch, chain, guessed):
    agrees(both, monkeypatch, chain, [x[3] for x in motion(chain, 5)], guessed)


@needs_kernel
@pytest.mark.parametrize("guessed", [False, True])
def test_a_motion_is_the_python_result(monkeypatch, chain, guessed):
    agrees(both, monkeypatch, chain, motion(chain, 40), guessed)


@needs_kernel
def test_given_idle_velocities_are_the_python_result(monkeypatch, chain):
    qa, dqa, ddqa = motion(chain, 12)
    ni = len(chain.idle)
    one = np.linspace(0.5, -0.8, ni)
    py, cc = both(monkeypatch, chain, qa, dqa, ddqa, dq_idle=one)
    assert close(py, cc), np.abs(py - cc).max()
    rows = np.outer(np.linspace(-1.0, 1.0, 12), np.linspace(0.2, 1.0, ni))
    py_rows, cc_rows = both(monkeypatch, chain, qa, dqa, ddqa, dq_idle=rows)
    assert close(py_rows, cc_rows), np.abs(py_rows - cc_rows).max()
    py1, cc1 = both(monkeypatch, chain, qa[5], dqa[5], ddqa[5], dq_idle=one,
                    actuator_weights=np.linspace(1.0, 2.0, chain.na))
    assert close(py1, cc1)


@needs_kernel
def test_idle_velocities_change_the_compiled_forces(monkeypatch):
    """The rod of the five-bar is not axisymmetric: its spin has a gyroscopic share."""
    c = CHAINS["fivebar_rod"]()
    qa, dqa, ddqa = motion(c, 6)
    spin = both(monkeypatch, c, qa, dqa, ddqa, dq_idle=np.array([2.0]))[1]
    zero = both(monkeypatch, c, qa, dqa, ddqa)[1]
    assert np.abs(spin - zero).max() > 1e-3 * np.abs(zero).max()


@needs_kernel
def test_compiled_forces_drive_constraint_dynamics(monkeypatch, chain):
    """The independent route: pin.constraintDynamics driven by the compiled forces."""
    qa, dqa, ddqa = motion(chain, 8)
    tau, check = judged_by_constraint_dynamics(monkeypatch, chain, (qa, dqa, ddqa))
    assert check.ok(1e-9), check
    assert not noc.check_constraint_dynamics(chain, qa, dqa, ddqa,
                                             tau_a=tau * (1 + 1e-6)).ok(1e-9)


@needs_kernel
def test_compiled_forces_with_idle_velocities_drive_constraint_dynamics(monkeypatch, chain):
    """With dq_idle: constraintDynamics at the state's q, dq gives the state's ddq back."""
    qa, dqa, ddqa = (x[4] for x in motion(chain, 8))
    v = np.linspace(0.5, -0.8, len(chain.idle))
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, dq_idle=v)
    monkeypatch.setenv("NOC_KERNEL", "python")
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, dq_idle=v)
    ddq = constraint_dynamics(chain, res.q, res.dq, tau)
    scale = max(1.0, float(np.abs(res.ddq).max()))
    assert np.abs(ddq - res.ddq).max() <= 1e-9 * scale
    wrong = constraint_dynamics(chain, res.q, res.dq, tau * (1 + 1e-6))
    assert np.abs(wrong - res.ddq).max() > 1e-9 * scale


@needs_kernel
def test_compare_mode_catches_a_planted_wrong_kernel(monkeypatch, chain):
    """NOC_KERNEL=compare (the suite's mode) raises on a kernel 1e-9 off, and passes it not."""
    qa, dqa, ddqa = motion(chain, 3)
    calls = []  # the first (a motion, no dq_idle) gives the Python result checked at the end
    for kw in ({}, {"dq_idle": np.ones(len(chain.idle))}):
        calls += [lambda kw=kw: noc.inverse_dynamics(chain, qa, dqa, ddqa, **kw),
                  lambda kw=kw: noc.inverse_dynamics(chain, qa[1], dqa[1], ddqa[1], **kw)]
    planted_off_is_caught(monkeypatch, chain, compiled_hybrid.hybrid_kernel_of, "hybrid",
                          *calls, match="tau_a differs")


@needs_kernel
def test_a_kernel_on_other_masses_is_caught(monkeypatch, chain):
    """The comparison can fail: a kernel built on a model with every mass 0.1 % off."""
    qa, dqa, ddqa = motion(chain, 4)
    a_heavier_kernel_differs(monkeypatch, chain, compiled_hybrid.hybrid_kernel_of,
                             (qa, dqa, ddqa))
    monkeypatch.setenv("NOC_KERNEL", "compare")
    with pytest.raises(noc.KernelMismatch):
        noc.inverse_dynamics(chain, qa, dqa, ddqa)


@needs_kernel
def test_what_the_kernel_hands_back_gives_the_python_error(monkeypatch):
    """A motion out of the workspace: the same error, sample and message on both paths."""
    c = CHAINS["fivebar_rod"]()
    qa0 = c.qa_of(c.q_reference)
    qa = qa0 + np.linspace(0.0, 3.0, 30)[:, None] * np.array([-1.0, 1.0])
    z = np.zeros_like(qa)
    errors = {}
    for path in ("python", "compiled", "compare"):
        monkeypatch.setenv("NOC_KERNEL", path)
        with pytest.raises(noc.NocError) as info:
            noc.inverse_dynamics(c, qa, z, z)
        errors[path] = (type(info.value), info.value.sample, str(info.value))
    assert errors["python"] == errors["compiled"] == errors["compare"]


@needs_kernel
def test_the_kernel_refuses_wrong_sizes_without_crashing(chain):
    """The kernel's boundary checks its sizes (a wrong call is a ValueError, not a crash)."""
    module = loader._load()[0]
    kernel = compiled_hybrid.hybrid_kernel_of(module, chain)
    q0 = chain.reference_start.q
    qa, dqa, ddqa = motion(chain, 3)
    ni = len(chain.idle)
    with pytest.raises((ValueError, TypeError)):
        kernel.hybrid_from(q0, qa[0], dqa[0], ddqa[0], np.zeros(ni + 1), False, True)
    with pytest.raises((ValueError, TypeError)):
        kernel.hybrid_motion(q0[:-1], qa, dqa, ddqa, np.zeros((3, ni)), False, True)
    with pytest.raises((ValueError, TypeError)):
        kernel.hybrid_motion(q0, qa, dqa[:2], ddqa, np.zeros((3, ni)), False, True)


#: the published robots with idle spins (Gepetto's example-parallel-robots, opt in: the
#: folder of robots in NOC_EXAMPLE_PARALLEL_ROBOTS; tests/noc/published/README.md)
PUBLISHED = ("5bar_linkage", "cassie_like", "digit_like", "disney_like", "robot_delta",
             "wl16_like")


@needs_kernel
@pytest.mark.parametrize("name", PUBLISHED)
def test_the_published_robots_with_idle_spins_run_compiled(monkeypatch, name):
    """Their test motions (test_example_parallel_robots.motion) on both paths, to 1e-10."""
    import os
    import warnings

    root = os.environ.get("NOC_EXAMPLE_PARALLEL_ROBOTS")
    if not root:
        pytest.skip("set NOC_EXAMPLE_PARALLEL_ROBOTS to the folder of example-parallel-robots")
    from _files import load
    from test_example_parallel_robots import motion as published_motion

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a nearly idle spin is announced by a warning
        c = load(Path(root) / name)
    assert c.idle and not c.internal_forces
    qa, dqa, ddqa = published_motion(c, name)
    py, cc = both(monkeypatch, c, qa, dqa, ddqa)
    assert close(py, cc), np.abs(py - cc).max()
    v = np.linspace(0.1, 0.3, len(c.idle))
    py, cc = both(monkeypatch, c, qa[4], dqa[4], ddqa[4], dq_idle=v)
    assert close(py, cc), np.abs(py - cc).max()


@needs_kernel
def test_a_condition_above_the_kernel_threshold_is_handed_back(monkeypatch, chain):
    """A kernel whose threshold every Phi_u exceeds hands back: the Python result, exactly."""
    from noc.compiled.rows import rows_spec

    module = loader._load()[0]
    rows, idle = compiled_hybrid.hybrid_spec(chain)
    strict = module.ChainKernel(
        chain.model, rows_spec(chain), np.asarray(chain.idx_a, dtype=float),
        np.asarray(chain.idx_u, dtype=float), np.asarray(chain.idx_qa, dtype=float), rows,
        chain.tol, chain.max_iter, 1.0, idle)  # condition numbers are at least 1
    qa, dqa, ddqa = motion(chain, 4)
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    monkeypatch.setitem(chain.__dict__, "_compiled_kernel", (chain.model, strict))
    calls = spied(monkeypatch, HYBRID)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    assert np.array_equal(noc.inverse_dynamics(chain, qa, dqa, ddqa), py)
    assert calls == [False]
