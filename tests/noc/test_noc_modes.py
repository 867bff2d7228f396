"""One assembly mode per motion (issue 23), on an MJCF five-bar checked against MuJoCo.

The five-bar of ``robots/fivebar`` (motors at the two base pivots, a ``connect`` at the end
point) is written twice, with its first ``<key>`` in each of its two assembly modes. The
forces are compared with MuJoCo's own rigid-body terms: ``mj_rne`` (M qacc + bias) projected
through MuJoCo's constraint Jacobian of the connect, with the passive velocities and
accelerations solved from that Jacobian (its rate by a fourth-order central difference), so
that nothing but the configurations comes from noc, and those are checked to close MuJoCo's
constraint and to be in the mode of MuJoCo's pose.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from common import ROOT

import noc
from noc.cli import main
from noc.model import tracking

mujoco = pytest.importorskip("mujoco")

FIVEBAR = ROOT / "robots" / "fivebar" / "fivebar.xml"
QA0 = np.array([0.1, -0.1])
AMP, W = np.array([0.5, -0.4]), 2.0 * np.pi


def motion(n: int, duration: float = 1.0):
    """t, qa, dqa, ddqa of qa0 + amp sin(w t), n samples over ``duration`` s."""
    t = np.linspace(0.0, duration, n)[:, None]
    s, c = np.sin(W * t), np.cos(W * t)
    return t[:, 0], QA0 + AMP * s, AMP * W * c, -AMP * W * W * s


def modes_at_qa0():
    """The two closed configurations at QA0: the zero pose's mode, then the other."""
    chain = noc.chain_from_mjcf(FIVEBAR)
    modes = noc.assembly_modes(chain, QA0)
    assert len(modes) == 2
    return modes[0].q, modes[1].q


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """{"A": path, "B": path}: the five-bar with its first keyframe in mode A or B."""
    folder = tmp_path_factory.mktemp("fivebar_modes")
    text = FIVEBAR.read_text()
    out = {}
    for label, q in zip("AB", modes_at_qa0(), strict=True):
        key = " ".join(repr(float(x)) for x in q)
        path = folder / f"fivebar_{label}.xml"
        path.write_text(text.replace("</mujoco>", f'  <keyframe><key name="start" qpos="{key}"/>'
                                     "</keyframe>\n</mujoco>"))
        out[label] = path
    return out


def _jacobian(m, d, q):
    """MuJoCo's constraint Jacobian of the connect at q, (3, nv), and its position error."""
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    J = d.efc_J.reshape(d.nefc, m.nv)[rows]
    return J.copy(), float(np.linalg.norm(d.efc_pos[rows]))


def mujoco_forces(path, Q, dqa, ddqa, a=(0, 2), u=(1, 3)):
    """tau_a from MuJoCo's rigid-body terms, at noc's closed configurations Q (N, nq)."""
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    a, u = list(a), list(u)
    out = np.empty((len(Q), len(a)))
    h = 1e-3
    for k, q in enumerate(Q):
        J, gap = _jacobian(m, d, q)
        assert gap < 1e-10  # noc's configuration closes MuJoCo's connect
        pinv = np.linalg.pinv(J[:, u])
        X = pinv @ J[:, a]
        dq = np.zeros(m.nv)
        dq[a], dq[u] = dqa[k], -X @ dqa[k]
        # d/dt (J) dq by a fourth-order central difference along dq (hinges: q + s dq)
        Jd = [_jacobian(m, d, q + s * h * dq)[0] for s in (-2, -1, 1, 2)]
        dJ = (Jd[0] - 8 * Jd[1] + 8 * Jd[2] - Jd[3]) / (12 * h)
        ddq = np.zeros(m.nv)
        ddq[a] = ddqa[k]
        ddq[u] = -pinv @ (J[:, a] @ ddqa[k] + dJ @ dq)
        d.qpos[:], d.qvel[:] = q, dq
        mujoco.mj_forward(m, d)
        d.qacc[:] = ddq
        tau = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 1, tau)
        out[k] = tau[a] - X.T @ tau[u]
    return out


def close(tau, ref, rtol=1e-8):
    """|tau - ref| within rtol of the largest |ref| (the difference stencil's accuracy)."""
    return float(np.abs(tau - ref).max()) <= rtol * float(np.abs(ref).max())


# ---------------------------------------------------------------------------- the modes


def test_a_five_bar_has_exactly_two_assembly_modes_inside_its_workspace():
    # motors at the two base pivots: the end point is where two circles (the distal links
    # about the elbows) meet, two points; the four "elbow" choices of the inverse kinematics
    # are working modes, not assembly modes. URDF + YAML and MJCF agree.
    for chain in (noc.chain_from_mjcf(FIVEBAR),
                  noc.chain_from_urdf(ROOT / "robots" / "fivebar" / "fivebar.urdf",
                                      closures=ROOT / "robots" / "fivebar" / "fivebar.yaml")):
        for qa in (QA0, np.array([0.4, 0.3]), np.array([-0.3, -0.5])):
            modes = noc.assembly_modes(chain, qa, starts=200)
            assert len(modes) == 2
            assert modes[0].reference and not modes[1].reference
            assert {m.signature for m in modes} == {1, -1}
            for m in modes:
                assert np.linalg.norm(chain.residual(m.q)) <= 1e-12
                assert np.array_equal(chain.qa_of(m.q), qa)
            assert modes[0].distance < modes[1].distance
            # the reference mode is the one the completion reaches from the reference pose
            assert np.allclose(modes[0].q, chain.complete(qa), atol=1e-10)


def test_modes_turned_by_whole_turns_are_one_and_a_bad_start_count_is_refused():
    chain = noc.chain_from_mjcf(FIVEBAR)
    q = noc.assembly_modes(chain, QA0)[1].q
    turned = q + np.array([0.0, 2 * np.pi, 0.0, -4 * np.pi])
    assert np.linalg.norm(noc.model.modes.pose_distance(chain, q, turned)) < 1e-12
    with pytest.raises(noc.ShapeError):
        noc.assembly_modes(chain, QA0, starts=0)
    assert noc.assembly_modes(chain, np.array([1.0, -1.0]), starts=8) == ()  # out of reach


# ------------------------------------------------------------- forces against MuJoCo's


@pytest.mark.parametrize("label", ["A", "B"])
def test_without_q_guess_the_forces_are_those_of_the_mode_mujocos_pose_is_in(files, label):
    chain = noc.chain_from_mjcf(files[label])
    q_key = modes_at_qa0()["AB".index(label)]
    assert np.allclose(chain.q_reference, q_key, atol=0)  # the file's keyframe
    _, QA, DQA, DDQA = motion(101)
    res = noc.inverse_dynamics_result(chain, QA, DQA, DDQA)
    assert np.allclose(res.q[0], q_key, atol=1e-12)
    sign = tracking.mode_of(chain, q_key)
    assert all(tracking.mode_of(chain, q) == sign for q in res.q)
    assert np.all(res.mode == sign)
    ref = mujoco_forces(files[label], res.q, DQA, DDQA)
    assert close(res.tau_a, ref)
    # the other mode's forces differ: the comparison tells the modes apart
    other = noc.inverse_dynamics(chain, QA, DQA, DDQA,
                                 q_guess=modes_at_qa0()[1 - "AB".index(label)])
    assert np.abs(other - res.tau_a).max() > 1e-3 * np.abs(ref).max()


def test_q_guess_picks_the_other_mode_and_mujoco_agrees(files):
    chain = noc.chain_from_mjcf(files["A"])
    _, QA, DQA, DDQA = motion(101)
    q_b = modes_at_qa0()[1]
    res = noc.inverse_dynamics_result(chain, QA, DQA, DDQA, q_guess=q_b)
    assert np.allclose(res.q[0], q_b, atol=1e-10)
    assert np.all(res.mode == tracking.mode_of(chain, q_b))
    assert tracking.mode_of(chain, res.q[-1]) == tracking.mode_of(chain, q_b)
    assert close(res.tau_a, mujoco_forces(files["A"], res.q, DQA, DDQA))
    # the same through every function that completes poses
    tau = noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=q_b)
    assert np.abs(tau - res.tau_a).max() <= 1e-12 * np.abs(tau).max()
    jsm = noc.joint_space_model(chain, QA, DQA, q_guess=q_b)
    assert np.allclose(np.einsum("nij,nj->ni", jsm.I, DDQA) + np.einsum("nij,nj->ni", jsm.C, DQA)
                       - jsm.tau_g, tau,
                       rtol=0, atol=1e-9 * np.abs(tau).max())
    fwd = noc.forward_dynamics(chain, QA, DQA, tau, q_guess=q_b)
    assert np.allclose(fwd, DDQA, rtol=0, atol=1e-8 * np.abs(DDQA).max())
    chain_b = noc.chain_from_mjcf(files["B"])
    assert np.abs(noc.inverse_dynamics(chain_b, QA, DQA, DDQA) - tau).max() <= \
        1e-10 * np.abs(tau).max()


def test_independent_samples_each_start_from_their_own_row(files):
    chain = noc.chain_from_mjcf(files["A"])
    _, QA, DQA, DDQA = motion(11)
    q_a, q_b = modes_at_qa0()
    starts = np.array([q_a if k % 2 else q_b for k in range(11)])
    res = noc.inverse_dynamics_result(chain, QA, DQA, DDQA, q_guess=starts)
    assert list(res.mode) == [tracking.mode_of(chain, s) for s in starts]
    with pytest.raises(noc.ShapeError, match="one start per sample"):
        noc.inverse_dynamics(chain, QA, DQA, DDQA, q_guess=starts[:5])


def test_the_cli_with_and_without_q_guess_gives_mujocos_forces(files, tmp_path, capsys):
    t, QA, DQA, DDQA = motion(101)
    traj = tmp_path / "motion.csv"
    rows = ["t,theta1,theta2,dtheta1,dtheta2,ddtheta1,ddtheta2"] + [
        ",".join(repr(float(x)) for x in row) for row in np.column_stack([t, QA, DQA, DDQA])]
    traj.write_text("\n".join(rows) + "\n")
    chain = noc.chain_from_mjcf(files["A"])
    for guess, label in ((None, "A"), (modes_at_qa0()[1], "B")):
        out = tmp_path / f"f{label}.csv"
        argv = ["inverse-dynamics", "--mjcf", str(files["A"]), "--trajectory", str(traj),
                "-o", str(out), "--quiet"]
        if guess is not None:
            argv.append("--q-guess=" + ",".join(repr(float(x)) for x in guess))
        assert main(argv) == 0
        stdout = capsys.readouterr().out
        res = noc.inverse_dynamics_result(chain, QA, DQA, DDQA, q_guess=guess)
        sign = "+" if res.mode[0] > 0 else "-"
        origin = "the reference pose's" if guess is None else "--q-guess's"
        assert f"assembly mode {sign} ({origin}) at the first sample (t = 0 s)" in stdout
        tau = np.loadtxt(out, delimiter=",", skiprows=1)[:, 1:]
        assert close(tau, mujoco_forces(files["A"], res.q, DQA, DDQA))


def test_noc_modes_prints_both_modes_as_a_table(files, capsys):
    assert main(["modes", "--mjcf", str(files["B"]), "--qa", "0.1,-0.1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "assembly modes at qa = (0.1, -0.1): 2 found from 64 starts"
    q_a, q_b = modes_at_qa0()
    assert out[2].split()[:2] == ["1*", "+" if tracking.mode_of(
        noc.chain_from_mjcf(files["B"]), q_b) > 0 else "-"]
    got = np.array([float(x) for x in out[2].split()[-1].split(",")])
    assert np.allclose(got, q_b, atol=1e-9)
    assert main(["modes", "--mjcf", str(files["B"]), "--qa", "0.1"]) == 2
    assert "--qa has 1 values; give one per actuated joint" in capsys.readouterr().err
    assert main(["modes", "--mjcf", str(files["B"]), "--qa", "1,-1", "--starts", "4"]) == 2
    assert "outside the workspace" in capsys.readouterr().err


# ---------------------------------------------------------- coarse, singular, planted


def test_a_fast_motion_sampled_coarsely_keeps_the_mode_tracked_at_a_fine_step(files):
    chain = noc.chain_from_mjcf(files["A"])
    fine = noc.inverse_dynamics_result(chain, *motion(2001, 0.5)[1:])
    for n in (3, 5, 6, 11):  # a tenth of a period of qa per step or more
        _, QA, DQA, DDQA = motion(n, 0.5)
        try:
            coarse = noc.inverse_dynamics_result(chain, QA, DQA, DDQA)
        except noc.ModeChange as exc:  # the clear error is allowed, never the other mode
            assert exc.sample is not None
            continue
        at = np.round(np.linspace(0, 2000, n)).astype(int)
        assert np.abs(coarse.tau_a - fine.tau_a[at]).max() <= 1e-9 * np.abs(fine.tau_a).max()
        assert np.all(coarse.mode == fine.mode[0])


def _reach(chain):
    """The s at which qa = (s, -s) puts the elbows 2 x 0.16 m apart: the fold of the workspace.

    There the distal links are collinear, the two modes merge, Phi_u is singular.
    """
    import pinocchio as pin
    m, d = chain.model, chain.model.createData()

    def gap(s):
        pin.forwardKinematics(m, d, np.array([s, 0.0, -s, 0.0]))
        return np.linalg.norm(d.oMi[2].translation - d.oMi[4].translation) - 0.32

    lo, hi = 0.5, 1.0  # gap < 0 at 0.5, > 0 at 1.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) < 0 else (lo, mid)
    return lo


def test_a_motion_that_reaches_the_parallel_singularity_is_named():
    chain = noc.chain_from_mjcf(FIVEBAR)
    reach = _reach(chain)
    t = np.linspace(0.0, 1.0, 101)
    s = reach * (1.0 - 1e-10) * np.sin(np.pi * t)  # out to within 1e-10 of the fold, back
    QA = np.column_stack([s, -s])
    zero = np.zeros_like(QA)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            noc.inverse_dynamics(chain, QA, zero, zero)
        except (noc.ModeChange, noc.SingularConfiguration, noc.NotConverged) as exc:
            assert exc.sample is not None and 40 <= exc.sample <= 60
            assert f"sample {exc.sample}:" in str(exc)
            return
    near = [w.message for w in caught if isinstance(w.message, noc.NearSingularity)]
    assert len(near) == 1 and 50 in near[0].samples and 0 not in near[0].samples
    assert "50" in str(near[0]) and near[0].threshold == tracking.NEAR_SINGULAR
    # and away from the fold, no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", noc.NearSingularity)
        noc.inverse_dynamics(chain, 0.5 * QA, zero, zero)


def test_a_motion_past_the_fold_is_a_clear_error_naming_the_first_sample_beyond():
    chain = noc.chain_from_mjcf(FIVEBAR)
    reach = _reach(chain)
    s = np.linspace(0.0, 1.1 * reach, 23)
    beyond = int(np.argmax(s > reach))
    QA = np.column_stack([s, -s])
    zero = np.zeros_like(QA)
    with pytest.raises((noc.ModeChange, noc.NotConverged, noc.SingularConfiguration)) as info:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", noc.NearSingularity)
            noc.inverse_dynamics(chain, QA, zero, zero)
    assert info.value.sample in (beyond - 1, beyond)
    assert str(info.value).startswith(f"sample {info.value.sample}: ")


def test_a_planted_mode_switch_is_caught(files, monkeypatch):
    chain = noc.chain_from_mjcf(files["A"])
    _, QA, DQA, DDQA = motion(51, 0.2)  # monotonic: no two samples share their qa
    good = noc.inverse_dynamics(chain, QA, DQA, DDQA)
    newton = type(chain)._newton
    other = noc.assembly_modes(noc.chain_from_mjcf(FIVEBAR), QA[20], starts=32)[1].q

    def planted(self, qa, q0, data=None, owned=False):
        # at sample 20's actuated coordinates, Newton lands on the other mode
        if np.allclose(qa, QA[20], atol=1e-14, rtol=0):
            return newton(self, qa, other, data)
        return newton(self, qa, q0, data, owned)

    monkeypatch.setattr(type(chain), "_newton", planted)
    with pytest.raises(noc.ModeChange) as info:
        noc.inverse_dynamics(chain, QA, DQA, DDQA)
    exc = info.value
    assert exc.sample == 20 and exc.mode_before == -exc.mode_after
    assert str(exc).startswith("sample 20: assembly mode change")
    assert np.isfinite(exc.condition_number) and exc.condition_number >= 1.0
    monkeypatch.undo()
    assert np.array_equal(noc.inverse_dynamics(chain, QA, DQA, DDQA), good)


def test_a_planted_jump_within_the_same_sign_is_caught(files, monkeypatch):
    chain = noc.chain_from_mjcf(files["A"])
    _, QA, DQA, DDQA = motion(51)
    monkeypatch.setattr(tracking, "CONTRACTION", -1.0)  # every correction is a jump
    with pytest.raises(noc.ModeChange) as info:
        noc.inverse_dynamics(chain, QA, DQA, DDQA)
    assert info.value.kind == "jump" and info.value.sample == 1


def test_a_reference_pose_that_does_not_close_is_projected_and_reported(files, tmp_path,
                                                                          capsys):
    text = files["A"].read_text()
    q_a = modes_at_qa0()[0]
    bad = q_a + np.array([0.0, 0.05, 0.0, -0.03])
    path = tmp_path / "open_key.xml"
    key = " ".join(repr(float(x)) for x in bad)
    path.write_text(text.replace('qpos="' + " ".join(repr(float(x)) for x in q_a) + '"',
                                 f'qpos="{key}"'))
    chain = noc.chain_from_mjcf(path)
    # the reference pose is the closed pose closest to the keyframe's, every joint free
    moved = np.linalg.norm(pin.difference(chain.model, bad, chain.q_reference))
    assert 0.01 < moved < np.linalg.norm(pin.difference(chain.model, bad, q_a))
    assert np.linalg.norm(chain.residual(chain.q_reference)) <= 1e-12
    assert chain.reference_start.moved == 0.0
    assert tracking.mode_of(chain, chain.q_reference) == tracking.mode_of(chain, q_a)
    assert main(["view", "--mjcf", str(path), "--html", str(tmp_path / "v.html")]) == 0
    assert main(["info", "--mjcf", str(path)]) == 0
    # a given q_reference that does not close is projected when used, and reported
    given = noc.chain_from_mjcf(path, q_reference=bad)
    assert np.array_equal(given.q_reference, bad)
    start = given.reference_start
    assert start.moved == pytest.approx(moved, rel=1e-9)
    assert np.allclose(start.q, chain.q_reference, atol=1e-9)


def test_noc_info_names_the_reference_mode_and_completes_q_guess_in_its_own(files, capsys):
    assert main(["info", "--mjcf", str(files["A"])]) == 0
    out = capsys.readouterr().out
    chain = noc.chain_from_mjcf(files["A"])
    q_a, q_b = modes_at_qa0()
    sign = {1: "+", -1: "-"}
    assert (f"assembly mode {sign[tracking.mode_of(chain, q_a)]} (the reference pose's): "
            f"elbow1 = {q_a[1]:.6g}, elbow2 = {q_a[3]:.6g}") in out
    rough = q_b + 0.01  # near mode B, not closed, qa off by 0.01
    assert main(["info", "--mjcf", str(files["A"]),
                 "--q-guess=" + ",".join(repr(float(x)) for x in rough)]) == 0
    out = capsys.readouterr().out
    assert f"assembly mode {sign[tracking.mode_of(chain, q_b)]} (--q-guess's)" in out
    assert main(["info", "--mjcf", str(files["A"]), "--q-guess", "1,2"]) == 2
    assert "--q-guess has 2 values; give nq = 4" in capsys.readouterr().err


def test_the_mjcf_reference_pose_is_the_first_keyframe_or_qpos0(tmp_path):
    text = FIVEBAR.read_text()
    q_b = modes_at_qa0()[1]
    key = " ".join(repr(float(x)) for x in q_b)
    unnamed = tmp_path / "unnamed.xml"  # Pinocchio's parser drops a key without a name
    unnamed.write_text(text.replace("</mujoco>", f'<keyframe><key qpos="{key}"/>'
                                    '<key name="later" qpos="0 0 0 0"/></keyframe></mujoco>'))
    assert np.array_equal(noc.chain_from_mjcf(unnamed).q_reference, q_b)
    short = tmp_path / "short.xml"
    short.write_text(text.replace("</mujoco>", '<keyframe><key qpos="0 1"/>'
                                  "</keyframe></mujoco>"))
    with pytest.raises(noc.InvalidFile, match="qpos must have 4 finite numbers"):
        noc.chain_from_mjcf(short)
    short.write_text(text.replace("</mujoco>", '<keyframe><key name="k" qpos="0 1"/>'
                                  "</keyframe></mujoco>"))
    with pytest.raises(noc.InvalidFile, match="Keyframe size does not match"):
        noc.chain_from_mjcf(short)  # a named key: Pinocchio's parser refuses it
    ref = tmp_path / "ref.xml"  # no keyframe: qpos0, the joints' ref, when it is not zero
    ref.write_text(text.replace('<joint name="elbow1" type="hinge" axis="0 -1 0"/>',
                                '<joint name="elbow1" type="hinge" axis="0 -1 0" ref="0.25"/>'))
    chain = noc.chain_from_mjcf(ref)
    assert chain.q_reference[1] == pytest.approx(0.25)
    assert noc.chain_from_mjcf(FIVEBAR).q_reference.tolist() == [0.0] * 4  # the zero pose


def test_the_cli_names_the_samples_near_the_singularity_in_one_warning_line(tmp_path, capsys):
    chain = noc.chain_from_mjcf(FIVEBAR)
    reach = _reach(chain)
    t = np.linspace(0.0, 1.0, 101)
    s = reach * (1.0 - 1e-10) * np.sin(np.pi * t)
    traj = tmp_path / "fold.csv"
    zero = np.zeros_like(t)
    rows = ["t,theta1,theta2,dtheta1,dtheta2,ddtheta1,ddtheta2"] + [
        ",".join(repr(float(x)) for x in row) for row in np.column_stack([t, s, -s, zero, zero,
                                                                          zero, zero])]
    traj.write_text("\n".join(rows) + "\n")
    status = main(["inverse-dynamics", "--mjcf", str(FIVEBAR), "--trajectory", str(traj), "-o",
                   str(tmp_path / "f.csv"), "--quiet", "--no-check"])
    err = capsys.readouterr().err
    assert status == 0
    lines = [x for x in err.splitlines() if "near a parallel singularity" in x]
    assert len(lines) == 1 and lines[0].startswith("noc inverse-dynamics: warning: 1 sample(s)")
    assert "line 52 (t = 0.5 s)" in lines[0]  # sample 50 is the file's line 52


def test_a_planted_mode_switch_on_the_cli_is_one_line_naming_the_line_and_time(
        files, tmp_path, monkeypatch, capsys):
    t, QA, DQA, DDQA = motion(51, 0.2)
    traj = tmp_path / "motion.csv"
    rows = ["t,theta1,theta2,dtheta1,dtheta2,ddtheta1,ddtheta2"] + [
        ",".join(repr(float(x)) for x in row) for row in np.column_stack([t, QA, DQA, DDQA])]
    traj.write_text("\n".join(rows) + "\n")
    other = noc.assembly_modes(noc.chain_from_mjcf(FIVEBAR), QA[20], starts=32)[1].q
    newton = noc.ClosedChain._newton

    def planted(self, qa, q0, data=None, owned=False):
        if np.allclose(qa, QA[20], atol=1e-14, rtol=0):
            return newton(self, qa, other, data)
        return newton(self, qa, q0, data, owned)

    monkeypatch.setattr(noc.ClosedChain, "_newton", planted)
    status = main(["inverse-dynamics", "--mjcf", str(files["A"]), "--trajectory", str(traj),
                   "-o", str(tmp_path / "f.csv"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1
    assert f"line 22 (t = {t[20]:.6g} s): assembly mode change" in err
    assert "--q-guess with nq = 4 values" in err and not (tmp_path / "f.csv").exists()


def test_the_predictors_tangent_is_the_least_squares_one(rng):
    # square (the 3-PSP's spherical cut, nu = 6: the factorisation), redundant rows (the
    # five-bar's point closure, nu = 2: the explicit inverse of the normal equations)
    from psp3_pin import Psp3
    for chain, qa in ((noc.chain_from_mjcf(FIVEBAR), QA0),
                      (Psp3().chain("spherical"), np.array([0.5, 0.45, 0.52]))):
        q = chain.complete(qa)
        P = chain._evaluate(q)[1]
        X = tracking.tangent(chain, P)
        ref = np.linalg.lstsq(P[:, chain.idx_u], P[:, chain.idx_a], rcond=None)[0]
        assert np.abs(X - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())
    for n in (1, 2, 3):
        A = rng.standard_normal((n, n))
        assert np.abs(tracking._inverse(A) @ A - np.eye(n)).max() < 1e-12
    assert tracking._inverse(np.zeros((2, 2))) is None
