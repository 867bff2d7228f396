"""The compiled path of task-space motions against an independent per-sample computation.

The reference is the public kinematics (:func:`psp3_pin.kinematics.inverse_kinematics` and
:func:`psp3_pin.kinematics.rates_from_task`) called on one sample at a time; every result of
``evaluate``, ``sample`` and ``state`` must agree with it to 1e-12, and every error must be the
one the reference raises on the whole batch.
"""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
from common import NONSYM
from trajectory_motions import MOTIONS, PARAMS, rel_err

from psp3_pin import kinematics as kin
from psp3_pin.errors import ShapeError, SingularConfiguration, WorkspaceError
from psp3_pin.fast import _task as kernel
from psp3_pin.kinematics import rates as kin_rates
from psp3_pin.trajectories import QuinticScalar, ScalarLaw, Sine, TaskSpaceMotion, aggressive
from psp3_pin.trajectories import task as task_module

TOL = 1e-12


class ShiftedSine(Sine):
    """A law the kernel does not know (a subclass): the laws are evaluated in Python."""


class Constant(ScalarLaw):
    """A law that returns float32 arrays: not the kernel's input, the reference path is used."""

    def __init__(self, value: float):
        self.value = value

    def evaluate(self, t):
        shape = np.shape(t)
        return (np.full(shape, self.value, dtype=np.float32), np.zeros(shape, dtype=np.float32),
                np.zeros(shape, dtype=np.float32))


def per_sample(motion: TaskSpaceMotion, t: np.ndarray) -> dict[str, np.ndarray]:
    """a, da, dda and task at each time, one reference call per sample."""
    rows = {"a": [], "da": [], "dda": [], "task": []}
    for tk in t:
        (z, dz, ddz), (th, dth, ddth), (ph, dph, ddph) = (
            (float(np.asarray(v).reshape(-1)[0]) for v in law.evaluate(np.array([tk])))
            for law in (motion.z, motion.theta, motion.phi))
        pose = kin.inverse_kinematics(motion.params, z, th, ph, check_limits=motion.check_limits)
        rates = kin.rates_from_task(motion.params, pose, dz, dth, dph, ddz, ddth, ddph)
        for key, value in (("a", pose.a), ("da", rates.da), ("dda", rates.dda),
                           ("task", (z, th, ph))):
            rows[key].append(value)
    return {key: np.array(value) for key, value in rows.items()}


def nonsym_motion() -> TaskSpaceMotion:
    z0 = float(kin.direct_kinematics(NONSYM, np.array(NONSYM.home_a)).position[2])
    return TaskSpaceMotion(NONSYM, Sine(z0, 0.03, 7.0), Sine(0.01, math.radians(12.0), 5.0),
                           QuinticScalar(math.radians(-10.0), math.radians(9.0), 1.2),
                           duration=1.5, name="nonsym")


FAST = {
    "aggressive": MOTIONS["aggressive"],
    "mixed": MOTIONS["task"],
    "nonsym": nonsym_motion(),
    "loose": TaskSpaceMotion(PARAMS, Sine(0.5, 0.02, 3.0), Sine(0.0, math.radians(60), 2.0),
                             Sine(0.1, math.radians(50), 1.0), 2.0, check_limits=False),
    "subclass laws": TaskSpaceMotion(PARAMS, ShiftedSine(0.5, 0.03, 4.0),
                                     ShiftedSine(0.0, math.radians(15), 3.0),
                                     QuinticScalar(-0.1, 0.1, 2.0), 2.0),
    "python laws": TaskSpaceMotion(PARAMS, ShiftedSine(0.5, 0.03, 4.0),
                                   Sine(0.0, math.radians(15), 3.0), Constant(0.1), 2.0),
}


@pytest.mark.parametrize("key", list(FAST))
def test_evaluate_and_state_match_per_sample_reference(key):
    motion = FAST[key]
    t = np.linspace(-0.3, motion.duration + 0.3, 257)
    want = per_sample(motion, t)
    got = motion.evaluate(t)
    for name in ("a", "da", "dda", "task"):
        assert rel_err(getattr(got, name), want[name]) < TOL, name
    for k in range(0, t.size, 16):
        state = motion.state(t[k])
        for name, value in zip(("a", "da", "dda"), state, strict=True):
            assert value.shape == (3,)
            assert rel_err(value, want[name][k]) < TOL, (name, k)


def test_sample_many_chunks_matches_reference():
    motion = aggressive()
    n = 3 * task_module.CHUNK + 17  # several chunks and a short last one
    traj = motion.sample(n)
    np.testing.assert_array_equal(traj.t, np.linspace(0.0, 2.0, n))
    pick = np.r_[0, task_module.CHUNK - 1, task_module.CHUNK, 2 * task_module.CHUNK + 5, n - 1]
    want = per_sample(motion, traj.t[pick])
    for name in ("a", "da", "dda", "task"):
        assert rel_err(getattr(traj, name)[pick], want[name]) < TOL, name


def test_sample_memory_is_about_the_output():
    motion = aggressive()
    motion.sample(10)  # compiles or loads the kernel outside the measurement
    n = 60_000
    tracemalloc.start()
    try:
        traj = motion.sample(n)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    output = sum(getattr(traj, name).nbytes for name in ("t", "a", "da", "dda", "task"))
    assert output == 13 * 8 * n
    # the output, one (N,) temporary of the time checks, and the chunks' working set
    assert peak < 1.2 * output + 2e6, (peak, output)


def test_user_times_are_copied():
    t = np.linspace(0.0, 1.0, 11)
    traj = aggressive().evaluate(t)
    t[3] = 5.0
    assert traj.t[3] == pytest.approx(0.3) and not traj.t.flags.writeable


# ------------------------------------------------------------------------- errors


def _outcome(call):
    try:
        call()
    except (WorkspaceError, ShapeError, SingularConfiguration) as err:
        return type(err), str(err), getattr(err, "sample", None), getattr(err, "row", None)
    return None


def _reference_batch(motion: TaskSpaceMotion, t: np.ndarray) -> None:
    """The reference functions on the whole batch, as the motion evaluated it before."""
    (z, dz, ddz), (th, dth, ddth), (ph, dph, ddph) = (
        law.evaluate(t) for law in (motion.z, motion.theta, motion.phi))
    pose = kin.inverse_kinematics(motion.params, z, th, ph, check_limits=motion.check_limits)
    kin.rates_from_task(motion.params, pose, dz, dth, dph, ddz, ddth, ddph)


class NanRate(ScalarLaw):
    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        return 0.0 * t, np.where(t > 1.0, np.nan, 0.0), 0.0 * t


BAD = {
    # a joint limit at the first samples, the gimbal singularity later: the reference checks
    # the gimbal first (over all samples), so that is the error
    "limit then gimbal": TaskSpaceMotion(PARAMS, Sine(0.5, 0.0, 1.0),
                                         QuinticScalar(0.0, math.radians(100), 2.0),
                                         Sine(0.0, 0.0, 1.0)),
    "angle limit": TaskSpaceMotion(PARAMS, Sine(0.5, 0.0, 1.0), Sine(0.0, math.radians(50), 1.0),
                                   Sine(0.0, 0.0, 1.0)),
    "no isogonic point": TaskSpaceMotion(PARAMS, Sine(0.5, 0.0, 1.0),
                                         Sine(0.0, math.radians(85), 1.0),
                                         Sine(0.0, math.radians(85), 1.3), check_limits=False),
    "too fast": TaskSpaceMotion(PARAMS, Sine(0.5, 0.01, 2e6), Sine(0.0, 0.0, 1.0),
                                Sine(0.0, 0.0, 1.0)),
    "nan rate": TaskSpaceMotion(PARAMS, Sine(0.5, 0.0, 1.0), NanRate(), Sine(0.0, 0.0, 1.0)),
}


@pytest.mark.parametrize("key", list(BAD))
def test_errors_are_those_of_the_reference(key):
    motion = BAD[key]
    n = task_module.CHUNK + 1000  # the offending samples in the second chunk too
    t = np.linspace(0.0, 2.0, n)
    want = _outcome(lambda: _reference_batch(motion, t))
    assert want is not None
    assert _outcome(lambda: motion.evaluate(t)) == want
    assert _outcome(lambda: motion.sample(n)) == want
    k = want[2] if want[2] is not None else want[3]
    assert _outcome(lambda: motion.state(t[k])) == _outcome(
        lambda: _reference_batch(motion, t[k:k + 1]))


@pytest.fixture
def threshold(monkeypatch):
    """Set the condition threshold of the reference rate systems (and of new motions)."""
    def set_threshold(value: float) -> None:
        monkeypatch.setattr(kin_rates, "CONDITION_THRESHOLD", value)
        monkeypatch.setattr(kin, "CONDITION_THRESHOLD", value)
    return set_threshold


def test_singular_samples_raise_the_documented_error(threshold):
    # the aggressive motion's rate systems have condition numbers 6.07 to 6.13: with a
    # threshold of 6.1 some samples are "singular"
    threshold(6.1)
    motion = aggressive()
    t = np.linspace(0.0, 2.0, 301)
    outcomes = [_outcome(lambda tk=tk: _reference_batch(motion, np.array([tk]))) for tk in t]
    bad = [k for k, out in enumerate(outcomes) if out is not None]
    assert 0 < len(bad) < t.size and all(outcomes[k][0] is SingularConfiguration for k in bad)
    with pytest.raises(SingularConfiguration) as info:
        motion.evaluate(t)
    with pytest.raises(SingularConfiguration) as ref:
        _reference_batch(motion, t)
    assert str(info.value) == str(ref.value)
    np.testing.assert_array_equal(info.value.q, ref.value.q)
    assert info.value.condition_number == ref.value.condition_number > 6.1
    with pytest.raises(SingularConfiguration):
        motion.state(t[bad[0]])
    good = next(k for k in range(t.size) if k not in bad)
    assert rel_err(motion.state(t[good])[2], per_sample(motion, t[good:good + 1])["dda"][0]) \
        < TOL


def test_inconclusive_bound_is_settled_by_the_exact_condition_number(threshold):
    # a threshold above every condition number (6.13) but below 4 times the bound: the kernel
    # refers every sample to the reference code, which accepts them all
    threshold(6.2)
    motion = aggressive()
    t = np.linspace(0.0, 2.0, 97)
    kern, par, _, _ = motion._compiled()
    vals = np.empty((9, t.size))
    for j, law in enumerate((motion.z, motion.theta, motion.phi)):
        for d, value in enumerate(law.evaluate(t)):
            vals[j + 3 * d] = value
    out = [np.empty((t.size, 3)) for _ in range(3)]
    status = np.empty(t.size, dtype=np.int8)
    kern.task_batch(par, vals, True, *out, status)
    assert np.all(status == kernel.REFER)
    want = per_sample(motion, t)
    got = motion.evaluate(t)
    for name in ("a", "da", "dda"):
        assert rel_err(getattr(got, name), want[name]) < TOL


@pytest.mark.parametrize("log_cond", [0.0, 2.0, 5.0, 8.0, 10.0, 12.0, 15.0])
def test_condition_bounds_hold(rng, log_cond):
    g = np.empty((9, 9))
    piv = np.empty(9, dtype=np.int64)
    x = np.empty(9)
    for _ in range(20):
        u, _ = np.linalg.qr(rng.standard_normal((9, 9)))
        v, _ = np.linalg.qr(rng.standard_normal((9, 9)))
        m = (u * np.logspace(0.0, -log_cond, 9)) @ v.T * rng.uniform(0.1, 10.0)
        sv = np.linalg.svd(m, compute_uv=False)
        cond = sv[0] / sv[-1]
        fro2 = float(np.sum(m * m))
        g[:] = m
        assert kernel._lu(g, piv)
        cheap = math.sqrt(fro2 * kernel._upper_inverse_fro2(g, x)) * kernel.L_INV_FRO
        tight = math.sqrt(fro2 * kernel._inverse_fro2(g, piv, x))
        if cond < 1e9:  # the bounds are certificates where the kernel relies on them
            assert cond <= tight * (1.0 + 1e-6) and tight <= 9.0 * cond * (1.0 + 1e-6)
            assert tight <= cheap * (1.0 + 1e-6)
