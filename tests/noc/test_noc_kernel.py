"""The compiled kernel noc._kernel against the Python path (issue 26, first kernel).

Both paths run on the 3-PSP cuts (closed form, and tracked from a guess), the five-bar
(URDF + YAML and MJCF: tracked, redundant rows), the 3-RPS (URDF + YAML and MJCF), the
3-PSP's MJCF and the Delta (URDF + YAML and MJCF: redundant rows by QR), one sample and a
motion; they agree to 1e-10 relative, and
the compiled forces drive Pinocchio's constraintDynamics to the prescribed accelerations.
The loader's choices (NOC_KERNEL, a kernel that does not load, another pin) are planted.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import noc
from noc.compiled import chains, loader

sys.path.insert(0, str(Path(__file__).resolve().parent / "kernel"))
import both_paths  # noqa: E402
from both_paths import (  # noqa: E402
    CHAINS,
    a_heavier_kernel_differs,
    agrees,
    built,
    chain_fixture,
    close,
    judged_by_constraint_dynamics,
    motion,
    needs_kernel,
    planted_off_is_caught,
    spied_inverse,
)

chain = chain_fixture(sorted(CHAINS))


def both(monkeypatch, chain, *args, **kw):
    """tau by the Python path and by the compiled path (which must not hand back): one
    sample by the lean entry, a batch by inverse_fast after the lean entry's None."""
    single = np.ndim(args[0]) == 1
    named = [("inverse_lean", True)] if single else [("inverse_lean", False),
                                                      ("inverse_fast", True)]
    return both_paths.both(monkeypatch, noc.inverse_dynamics, spied_inverse, chain, *args,
                           named=named, **kw)


@needs_kernel
@pytest.mark.parametrize("guessed", [False, True])
def test_one_sample_is_the_python_result(monkeypatch, chain, guessed):
    agrees(both, monkeypatch, chain, [x[3] for x in motion(chain, 5)], guessed)


@needs_kernel
@pytest.mark.parametrize("guessed", [False, True])
def test_a_motion_is_the_python_result(monkeypatch, chain, guessed):
    agrees(both, monkeypatch, chain, motion(chain, 60), guessed)


@needs_kernel
def test_compiled_forces_drive_constraint_dynamics(monkeypatch, chain):
    """The independent route: pin.constraintDynamics driven by the compiled forces."""
    tau, check = judged_by_constraint_dynamics(monkeypatch, chain, motion(chain, 8))
    assert np.array_equal(check.tau_a, tau)
    assert check.ok(1e-9), check


@needs_kernel
def test_a_planted_wrong_kernel_is_caught(monkeypatch, chain):
    """The comparison can fail: a kernel built on a model with every mass 0.1 % off."""
    a_heavier_kernel_differs(monkeypatch, chain, chains.kernel_of, motion(chain, 4))


@needs_kernel
def test_compare_mode_catches_a_planted_wrong_kernel(monkeypatch, chain):
    """NOC_KERNEL=compare (the suite's mode) raises on a kernel 1e-9 off, and passes it not."""
    qa, dqa, ddqa = motion(chain, 3)
    planted_off_is_caught(monkeypatch, chain, chains.kernel_of, "inverse",
                          lambda: noc.inverse_dynamics(chain, qa, dqa, ddqa),
                          match="tau_a differs")


@needs_kernel
def test_a_mode_change_is_still_reported(monkeypatch):
    """What the kernel hands back runs on the Python path: the same error, the same row."""
    c = CHAINS["fivebar-urdf"]()
    qa0 = c.qa_of(c.q_reference)
    qa = qa0 + np.linspace(0.0, 3.0, 40)[:, None] * np.array([1.0, -1.0])
    z = np.zeros_like(qa)
    errors = {}
    for path in ("python", "compiled"):
        monkeypatch.setenv("NOC_KERNEL", path)
        with pytest.raises(noc.NocError) as info:
            noc.inverse_dynamics(c, qa, z, z)
        errors[path] = (type(info.value), info.value.sample, str(info.value))
    assert errors["python"] == errors["compiled"]


def test_an_unknown_path_is_refused(monkeypatch):
    monkeypatch.setenv("NOC_KERNEL", "fortran")
    with pytest.raises(noc.InvalidChain,
                       match="NOC_KERNEL must be auto, compiled, python or compare"):
        loader.kernel_path()


def _reset(monkeypatch):
    monkeypatch.setattr(loader, "_module", None)
    monkeypatch.setattr(loader, "_cause", None)
    monkeypatch.setattr(loader, "_warned", False)


@pytest.fixture
def unloadable(monkeypatch):
    """A kernel that does not load: noc._kernel not built (the import planted to fail)."""
    _reset(monkeypatch)

    def fail():
        raise ImportError("No module named 'noc._kernel' (planted)")

    monkeypatch.setattr(loader, "_kernel_module", fail)


def test_compiled_without_a_kernel_says_why(monkeypatch, unloadable):
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    with pytest.raises(noc.KernelUnavailable) as info:
        loader.loaded_kernel()
    message = str(info.value)
    assert "\n" not in message and "is not built" in message and "(planted)" in message
    assert "pip install ." in message and "NOC_KERNEL=auto" in message


@needs_kernel
def test_a_kernel_built_for_another_pin_is_refused(monkeypatch):
    """The ABI of Model/Data changes between pin versions: the version is checked at import."""
    _reset(monkeypatch)
    monkeypatch.setattr(loader.pin, "__version__", "0.0.1")
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    with pytest.raises(noc.KernelUnavailable) as info:
        loader.loaded_kernel()
    message = str(info.value)
    assert "\n" not in message and "pin 0.0.1 is installed" in message
    assert f"pin=={loader._kernel_module().PINOCCHIO_VERSION}" in message


def test_auto_without_a_kernel_warns_once_and_runs_python(monkeypatch, unloadable):
    monkeypatch.setenv("NOC_KERNEL", "auto")
    c = CHAINS["psp3-spherical"]()
    qa, dqa, ddqa = (x[1] for x in motion(c, 3))
    with pytest.warns(noc.KernelWarning, match="the Python path runs") as record:
        tau = noc.inverse_dynamics(c, qa, dqa, ddqa)
        noc.inverse_dynamics(c, qa, dqa, ddqa)
    assert len([w for w in record if issubclass(w.category, noc.KernelWarning)]) == 1
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert np.array_equal(tau, noc.inverse_dynamics(c, qa, dqa, ddqa))


def test_python_path_never_loads(monkeypatch, unloadable):
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert loader.loaded_kernel() is None and loader._cause is None


@needs_kernel
@pytest.mark.parametrize("name", ["fivebar-urdf", "psp3-spherical"])
def test_a_guess_that_does_not_close_is_projected_first(monkeypatch, name):
    """The kernel takes a closed guess as it is, and another one after the projection: the
    lean entry hands a guess that does not close back (``guess_start``), and inverse_fast
    projects it (``start_q``) and runs compiled, one sample or a batch."""
    c = built(name)
    guess = c.q_reference + 1e-3 * np.cos(np.arange(c.nq))
    qa, dqa, ddqa = motion(c, 12)
    for args in ((qa[5], dqa[5], ddqa[5]), (qa, dqa, ddqa)):
        py, cc = both_paths.both(monkeypatch, noc.inverse_dynamics, spied_inverse, c, *args,
                                 named=[("inverse_lean", False), ("inverse_fast", True)],
                                 q_guess=guess)
        assert close(py, cc), np.abs(py - cc).max()


@needs_kernel
def test_an_edited_model_reaches_the_kernel(monkeypatch):
    """The kernel reads the chain's own model: an edited mass changes both paths alike."""
    c = built("fivebar-urdf")
    qa, dqa, ddqa = motion(c, 6)
    before = both(monkeypatch, c, qa, dqa, ddqa)[1]
    inertia = c.model.inertias[2]
    inertia.mass *= 2.0
    c.model.inertias[2] = inertia
    py, cc = both(monkeypatch, c, qa, dqa, ddqa)
    assert not close(before, cc, 1e-6) and close(py, cc)
