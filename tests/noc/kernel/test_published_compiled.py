"""The spatial arm closed by every axis kind, and the published robots, on the compiled kernel.

The arm of ``tests/noc/published/test_closure_kinds.py`` (six revolutes closed on the ground
through a revolute, prismatic, cylindrical, universal or planar closure): the compiled forces
equal the Python path's to 1e-10 (a spy: the kernel did not hand back) and those of the twin
(the closing joint in the tree, a weld judged by Pinocchio's constraintDynamics) to 1e-9.

The robots of Gepetto's example-parallel-robots (opt in, ``NOC_EXAMPLE_PARALLEL_ROBOTS``):
``noc.inverse_dynamics`` of each robot's test motion in compare mode (both paths, 1e-10);
a robot without idle coordinates must run compiled.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import noc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "published"))
import test_closure_kinds as tck  # noqa: E402
import test_example_parallel_robots as tepr  # noqa: E402
from _files import load, smooth_motion  # noqa: E402
from both_paths import needs_kernel, spied_inverse  # noqa: E402

pytestmark = needs_kernel


@pytest.mark.parametrize("kind", sorted(tck.KINDS))
def test_the_arm_closed_by_each_kind_runs_compiled(monkeypatch, kind):
    chain = tck.closure_form(kind)
    chain.dof  # noqa: B018 (the mobility counted: the kernel runs from the second call)
    qa, dqa, ddqa = smooth_motion(np.zeros(len(tck.KINDS[kind])), n=10,
                                  amplitude=tck.AMPLITUDE)
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    twin = noc.inverse_dynamics(tck.twin(kind), qa, dqa, ddqa)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied_inverse(monkeypatch)
    cc = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    assert calls == [True], "the compiled path handed the call back"
    scale = max(1.0, float(np.abs(twin).max()))
    assert float(np.abs(cc - py).max()) <= 1e-10 * float(np.abs(py).max())
    assert float(np.abs(cc - twin).max()) < 1e-9 * scale, kind


@pytest.mark.parametrize("name", sorted(tepr.ROBOTS))
def test_published_robots_agree_on_both_paths(monkeypatch, name):
    chain = load(tepr.folder(name))
    qa, dqa, ddqa = tepr.motion(chain, name)
    chain.dof  # noqa: B018
    monkeypatch.setenv("NOC_KERNEL", "compare")  # raises KernelMismatch where they differ
    calls = spied_inverse(monkeypatch)
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    assert tau.shape == (len(qa), chain.na) and np.isfinite(tau).all()
    if chain._idle is None:
        assert calls == [True], f"{name}: the compiled path handed the call back"
