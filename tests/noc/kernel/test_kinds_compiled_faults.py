"""Planted faults and bad input on the kernel's kind rows (issue 26, part kinds).

Faults in the kernel's spec (a tilted axis, a translation row turned, a wrong derivative of
a coupling), in the Python rows, and a kernel 1e-9 off are caught by the compare mode (the
kernel ran: a spy); a row's sign is no fault (it leaves L and the forces). A bad spec is
refused at the boundary, never a crash; the errors are the same on both paths.
"""

import numpy as np
import pinocchio as pin
import pytest
from both_paths import Off, close, needs_kernel, spied_inverse
from kind_chains import TIMES, kind_chain, mm, samples, tc

import noc
from noc.compiled import chains, loader
from noc.compiled import inverse as compiled_inverse
from noc.compiled import rows as compiled_rows
from noc.model import kinds

pytestmark = needs_kernel


def _planted_spec(monkeypatch, change):
    """rows_spec as the kernel reads it, with ``change(extras)`` applied to its extras."""
    real = compiled_rows.rows_spec

    def wrong(chain):
        closures, placements, extras = real(chain)
        return closures, placements, change(list(extras))

    monkeypatch.setattr(chains, "rows_spec", wrong)


def _compare_raises(monkeypatch, chain, qa, dqa, ddqa):
    """Compare mode on ``chain``: the kernel ran (no hand back) and KernelMismatch is raised."""
    monkeypatch.setenv("NOC_KERNEL", "compare")
    calls = spied_inverse(monkeypatch)
    with pytest.raises(noc.KernelMismatch, match="noc.inverse_dynamics"):
        noc.inverse_dynamics(chain, qa, dqa, ddqa)
    assert calls == [True]


def test_compare_passes_the_true_spec(monkeypatch):
    monkeypatch.setenv("NOC_KERNEL", "compare")
    for name in ("revolute", "polynomial coupling"):
        noc.inverse_dynamics(kind_chain(name), *samples(name))


def test_a_tilted_axis_in_the_spec_is_caught(monkeypatch):
    """A revolute's axis in c2 (B) tilted by 1e-4 rad: another mechanism, caught."""
    tilt = pin.exp3(np.array([1e-4, 0.0, 0.0]))

    def change(extras):
        T, N, B = extras[0]
        extras[0] = (T, N, np.ascontiguousarray(B @ tilt.T))
        return tuple(extras)

    _planted_spec(monkeypatch, change)
    _compare_raises(monkeypatch, kind_chain("revolute"), *samples("revolute"))


def test_a_wrong_sign_of_a_translation_row_is_not_a_fault_but_a_wrong_mix_is(monkeypatch):
    """A row's sign does not change L (nor the forces); a translation row mixed with another
    direction (here a prismatic's n1 row turned towards its axis a) is a wrong joint."""
    chain = kind_chain("prismatic")
    qa, dqa, ddqa = samples("prismatic")
    monkeypatch.setenv("NOC_KERNEL", "python")
    good = noc.inverse_dynamics(chain, qa, dqa, ddqa)

    def flip(extras):
        T, N, B = extras[0]
        extras[0] = (-T, N, B)
        return tuple(extras)

    _planted_spec(monkeypatch, flip)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    flipped = compiled_inverse.inverse_fast(kind_chain("prismatic"), qa, dqa, ddqa, None,
                                            False)
    assert flipped is not None and close(good, flipped)

    ev = chain._kind_rows[0]
    a = ev.N[0]  # a prismatic's rotation rows are (a, n1, n2): its axis first

    def mix(extras):
        T, N, B = extras[0]
        T = T.copy()
        T[0] = T[0] + 1e-3 * a
        extras[0] = (T, N, B)
        return tuple(extras)

    _planted_spec(monkeypatch, mix)
    _compare_raises(monkeypatch, kind_chain("prismatic"), qa, dqa, ddqa)


def test_a_wrong_coupling_derivative_in_the_spec_is_caught(monkeypatch):
    """The polynomial's derivative 0.1 % off: the residual (and q) stays right, L is wrong."""

    def change(extras):
        idx, off, c, dc, ddc = extras[0]
        extras[0] = (idx, off, c, dc * 1.001, ddc)
        return tuple(extras)

    _planted_spec(monkeypatch, change)
    name = "polynomial coupling"
    _compare_raises(monkeypatch, kind_chain(name), *samples(name))


def test_a_wrong_second_derivative_of_a_coupling_is_caught(monkeypatch):
    """The drift of the coupling (poly'') 0.1 % off: only the accelerations are wrong."""

    def change(extras):
        idx, off, c, dc, ddc = extras[0]
        extras[0] = (idx, off, c, dc, ddc * 1.001)
        return tuple(extras)

    _planted_spec(monkeypatch, change)
    name = "polynomial coupling"
    _compare_raises(monkeypatch, kind_chain(name), *samples(name))


def test_compare_catches_a_planted_wrong_python_row(monkeypatch):
    """The other way round: the Python rows' drift 0.1 % off, the kernel's right."""
    acceleration = kinds.KindRows.acceleration
    monkeypatch.setattr(kinds.KindRows, "acceleration",
                        lambda self, *args: acceleration(self, *args) * 1.001)
    _compare_raises(monkeypatch, kind_chain("universal"), *samples("universal"))


def test_compare_catches_a_kernel_1e9_off(monkeypatch):
    """NOC_KERNEL=compare raises on a kernel whose forces are 1e-9 relative off."""
    module = loader._load()[0]
    real = chains.kernel_of
    monkeypatch.setattr(compiled_inverse, "kernel_of",
                        lambda m, c: Off(real(module, c), "inverse"))
    _compare_raises(monkeypatch, kind_chain("cylindrical"), *samples("cylindrical"))


@pytest.mark.parametrize("change, what", [
    (lambda x: (x[0][:2],), "extras"),
    (lambda x: ((x[0][0], x[0][1], x[0][2][:1]),), "N and B"),
    (lambda x: ((x[0][0][:, :2], x[0][1], x[0][2]),), "3 columns"),
])
def test_a_bad_kind_spec_is_refused_not_a_crash(change, what):
    module = loader._load()[0]
    chain = kind_chain("prismatic")
    closures, placements, extras = compiled_rows.rows_spec(chain)
    with pytest.raises(ValueError, match=what):
        module.ChainKernel(chain.model, (closures, placements, change(list(extras))),
                           *_kernel_args(chain))


@pytest.mark.parametrize("index, value", [(0, 99.0), (1, -2.0), (3, 1e6)])
def test_a_coupling_index_outside_q_is_refused_not_a_crash(index, value):
    module = loader._load()[0]
    chain = kind_chain("polynomial coupling")
    closures, placements, extras = compiled_rows.rows_spec(chain)
    idx = extras[0][0].copy()
    idx[index] = value
    bad = ((idx, *extras[0][1:]),)
    with pytest.raises(ValueError, match="outside q or dq"):
        module.ChainKernel(chain.model, (closures, placements, bad), *_kernel_args(chain))


@pytest.mark.parametrize("code", [7.0, -1.0, np.nan, 2.5])
def test_an_unknown_kind_code_is_refused_not_a_crash(code):
    module = loader._load()[0]
    chain = kind_chain("planar")
    closures, placements, extras = compiled_rows.rows_spec(chain)
    closures = closures.copy()
    closures[0, 0] = code
    with pytest.raises(ValueError, match="unknown closure kind code"):
        module.ChainKernel(chain.model, (closures, placements, extras), *_kernel_args(chain))


def test_a_joint_outside_the_model_is_refused_not_a_crash():
    module = loader._load()[0]
    chain = kind_chain("planar")
    closures, placements, extras = compiled_rows.rows_spec(chain)
    closures = closures.copy()
    closures[0, 2] = chain.model.njoints
    with pytest.raises(ValueError, match="not in the model"):
        module.ChainKernel(chain.model, (closures, placements, extras), *_kernel_args(chain))


def _kernel_args(chain):
    from noc.model.tracking import NEAR_SINGULAR

    return (np.asarray(chain.idx_a, dtype=float), np.asarray(chain.idx_u, dtype=float),
            np.asarray(chain.idx_qa, dtype=float), chains.mode_rows(chain), chain.tol,
            chain.max_iter, 0.9 * NEAR_SINGULAR)


# ------------------------------------------------------------------ errors on both paths


@pytest.mark.parametrize("path", ["compiled", "python", "compare"])
def test_a_distance_of_zero_length_is_still_refused(monkeypatch, path):
    monkeypatch.setenv("NOC_KERNEL", path)
    a = kind_chain("distance")
    with pytest.raises(noc.InvalidChain, match='kind="point"') as err:
        noc.ClosedChain(pin.Model(a.model), [noc.Closure("c1", "c2", "distance", length=0.0)],
                        mm.ACTUATED, q_reference=a.q_reference)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("path", ["compiled", "python", "compare"])
def test_a_coupling_on_a_multi_dof_joint_is_still_refused(monkeypatch, path):
    monkeypatch.setenv("NOC_KERNEL", path)
    free = tc.tree()
    j = free.addJoint(3, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    free.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(noc.InvalidChain, match="one-dof") as err:
        noc.ClosedChain(free, [noc.JointCoupling("ball", "drive")], tc.ACTUATED)
    assert "\n" not in str(err.value)


def test_leaving_the_workspace_is_the_same_error_on_both_paths(monkeypatch):
    """The kernel hands the motion back where it cannot follow; Python reports it."""
    chain = kind_chain("revolute+coupling")
    qa, dqa, ddqa = samples("revolute", TIMES)  # reaches t = 5, beyond the workspace
    errors = {}
    for path in ("python", "compiled"):
        monkeypatch.setenv("NOC_KERNEL", path)
        with pytest.raises(noc.NocError) as err:
            noc.inverse_dynamics(chain, qa, dqa, ddqa)
        errors[path] = (type(err.value), str(err.value), getattr(err.value, "sample", None))
    assert errors["python"] == errors["compiled"]
    assert "\n" not in errors["python"][1]
