"""The compiled kernel noc._kernel against the Python path (issue 26, first kernel).

Both paths run on the 3-PSP cuts (closed form, and tracked from a guess), the five-bar
(URDF + YAML and MJCF: tracked, redundant rows), the 3-RPS (URDF + YAML and MJCF), the
3-PSP's MJCF and the Delta (URDF + YAML and MJCF: redundant rows by QR), one sample and a
motion; they agree to 1e-10 relative, and
the compiled forces drive Pinocchio's constraintDynamics to the prescribed accelerations.
The loader's choices (NOC_KERNEL, a kernel that does not load, another pin) are planted.
"""

from pathlib import Path

import numpy as np
import pytest

import noc
from noc.compiled import chains, loader
from noc.compiled import inverse as compiled_inverse

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"
FIVE = ROBOTS / "fivebar"

needs_kernel = pytest.mark.skipif(loader._load()[0] is None,
                                  reason="noc._kernel is not built here (pip install .)")


def _psp3(cut):
    from psp3_pin import Psp3

    return Psp3().chain(cut)


CHAINS = {
    "psp3-spherical": lambda: _psp3("spherical"),
    "psp3-platform": lambda: _psp3("platform"),
    "psp3-floating": lambda: _psp3("floating"),
    "fivebar-urdf": lambda: noc.chain_from_urdf(str(FIVE / "fivebar.urdf"),
                                                closures=str(FIVE / "fivebar.yaml")),
    "fivebar-mjcf": lambda: noc.chain_from_mjcf(str(FIVE / "fivebar.xml")),
    "3rps-urdf": lambda: noc.chain_from_urdf(str(ROBOTS / "3rps" / "robot.urdf"),
                                             closures=str(ROBOTS / "3rps" / "robot.yaml")),
    "3rps-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "3rps" / "rps3.xml")),
    "psp3-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "psp3" / "psp3.xml")),
    "delta-urdf": lambda: noc.chain_from_urdf(str(ROBOTS / "delta" / "delta.urdf"),
                                              closures=str(ROBOTS / "delta" / "delta.yaml")),
    "delta-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "delta" / "delta.xml")),
}


@pytest.fixture(scope="module", params=sorted(CHAINS))
def chain(request):
    c = CHAINS[request.param]()
    c.dof  # noqa: B018 (counts the mobility, as the first call of any function does)
    return c


def motion(chain, n):
    """A smooth motion of n samples near the reference, (n, na) each."""
    qa0 = chain.qa_of(chain.q_reference)
    t = np.linspace(0.0, 1.0, n)[:, None]
    w = np.linspace(1.0, 2.0, chain.na)[None, :]
    amp = 0.01
    qa = qa0 + amp * np.sin(w * t)
    dqa = amp * w * np.cos(w * t)
    ddqa = -amp * w**2 * np.sin(w * t)
    return qa, dqa, ddqa


def both(monkeypatch, chain, *args, **kw):
    """tau by the Python path and by the compiled path (which must not hand back)."""
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = noc.inverse_dynamics(chain, *args, **kw)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = []
    def spying(name, real):
        def spy(*a):
            out = real(*a)
            calls.append((name, out is not None))
            return out

        return spy

    for name in ("inverse_lean", "inverse_fast"):  # one sample: the lean entry; else fast
        monkeypatch.setattr(f"noc.dynamics.inverse.{name}",
                            spying(name, getattr(compiled_inverse, name)))
    cc = noc.inverse_dynamics(chain, *args, **kw)
    single = np.ndim(args[0]) == 1
    expected = [("inverse_lean", True)] if single else [("inverse_lean", False),
                                                          ("inverse_fast", True)]
    assert calls == expected, "the compiled path handed the call back"
    return py, cc


def close(a, b, rtol=1e-10):
    scale = max(float(np.abs(a).max()), 1e-300)
    return float(np.abs(a - b).max()) <= rtol * scale


@needs_kernel
@pytest.mark.parametrize("guessed", [False, True])
def test_one_sample_is_the_python_result(monkeypatch, chain, guessed):
    qa, dqa, ddqa = (x[3] for x in motion(chain, 5))
    kw = {"q_guess": chain.q_reference} if guessed else {}
    py, cc = both(monkeypatch, chain, qa, dqa, ddqa, **kw)
    assert py.shape == cc.shape == (chain.na,)
    assert close(py, cc), (py, cc)


@needs_kernel
@pytest.mark.parametrize("guessed", [False, True])
def test_a_motion_is_the_python_result(monkeypatch, chain, guessed):
    qa, dqa, ddqa = motion(chain, 60)
    kw = {"q_guess": chain.q_reference} if guessed else {}
    py, cc = both(monkeypatch, chain, qa, dqa, ddqa, **kw)
    assert py.shape == cc.shape == (60, chain.na)
    assert close(py, cc), np.abs(py - cc).max()


@needs_kernel
def test_compiled_forces_drive_constraint_dynamics(monkeypatch, chain):
    """The independent route: pin.constraintDynamics driven by the compiled forces."""
    qa, dqa, ddqa = motion(chain, 8)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    monkeypatch.setenv("NOC_KERNEL", "python")  # the check's own state by the other path
    check = noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=tau)
    assert np.array_equal(check.tau_a, tau)
    assert check.ok(1e-9), check


@needs_kernel
def test_a_planted_wrong_kernel_is_caught(monkeypatch, chain):
    """The comparison can fail: a kernel built on a model with one mass changed by 0.1 %."""
    module = loader._load()[0]
    qa, dqa, ddqa = motion(chain, 4)
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    wrong = chain.model.copy()
    for i in range(1, wrong.njoints):
        inertia = wrong.inertias[i]
        inertia.mass *= 1.001
        wrong.inertias[i] = inertia
    planted = chain.__class__.__new__(chain.__class__)
    planted.__dict__.update(chain.__dict__)
    planted.__dict__["model"] = wrong
    planted.__dict__.pop("_compiled_kernel", None)
    kernel = chains.kernel_of(module, planted)
    monkeypatch.setitem(chain.__dict__, "_compiled_kernel", (chain.model, kernel))
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    cc = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    assert not close(py, cc, 1e-6)


@needs_kernel
def test_compare_mode_catches_a_planted_wrong_kernel(monkeypatch, chain):
    """NOC_KERNEL=compare (the suite's mode) raises on a kernel 1e-9 off, and passes it not."""
    module = loader._load()[0]
    qa, dqa, ddqa = motion(chain, 3)
    monkeypatch.setenv("NOC_KERNEL", "compare")
    monkeypatch.delitem(chain.__dict__, "_compiled_kernel", raising=False)
    good = noc.inverse_dynamics(chain, qa, dqa, ddqa)  # the real kernel agrees
    real = chains.kernel_of(module, chain)

    class Off:  # the real kernel, with every force moved by 1e-9 relative
        def __getattr__(self, name):
            attr = getattr(real, name)
            if not name.startswith("inverse"):
                return attr
            return lambda *a: np.asarray(attr(*a)) * (1.0 + 1e-9)

    monkeypatch.setitem(chain.__dict__, "_compiled_kernel", (chain.model, Off()))
    with pytest.raises(noc.KernelMismatch, match="tau_a differs"):
        noc.inverse_dynamics(chain, qa, dqa, ddqa)
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert np.array_equal(noc.inverse_dynamics(chain, qa, dqa, ddqa), good)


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
    c = _psp3("spherical")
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
    """The kernel takes a closed guess as it is, and another one after the projection."""
    c = CHAINS[name]()
    c.dof  # noqa: B018
    guess = c.q_reference + 1e-3 * np.cos(np.arange(c.nq))
    qa, dqa, ddqa = motion(c, 12)
    for args in ((qa[5], dqa[5], ddqa[5]), (qa, dqa, ddqa)):
        py, cc = both(monkeypatch, c, *args, q_guess=guess)
        assert close(py, cc), np.abs(py - cc).max()


@needs_kernel
def test_an_edited_model_reaches_the_kernel(monkeypatch):
    """The kernel reads the chain's own model: an edited mass changes both paths alike."""
    c = CHAINS["fivebar-urdf"]()
    c.dof  # noqa: B018
    qa, dqa, ddqa = motion(c, 6)
    before = both(monkeypatch, c, qa, dqa, ddqa)[1]
    inertia = c.model.inertias[2]
    inertia.mass *= 2.0
    c.model.inertias[2] = inertia
    py, cc = both(monkeypatch, c, qa, dqa, ddqa)
    assert not close(before, cc, 1e-6) and close(py, cc)
