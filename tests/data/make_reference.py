"""Write tests/data/reference.npz: today's noc outputs, for tests/noc/test_noc_reference.py.

Run once, on the code before the per-sample state (commit 8414c64), from the repository's top
folder: ``python tests/data/make_reference.py``. The file is the record of what the code
computed then; the test compares the current code with it to 1e-12 relative. Do not re-run it
on new code to make a failing test pass.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import floatingrod as fr  # noqa: E402
import fourbar  # noqa: E402

import noc  # noqa: E402


def chains():
    """name -> (chain, [(qa, dqa, ddqa, q_guess or None)]) at aggressive states."""
    from common import NONSYM

    from psp3_pin import Psp3
    from psp3_pin.trajectories import aggressive

    out = {}
    for label, robot in (("psp3", Psp3()), ("nonsym", Psp3(NONSYM))):
        traj = aggressive(robot.params).sample(41)
        picks = [3, 11, 19, 27, 38]
        for cut in ("spherical", "platform", "floating"):
            states = [(traj.a[k], traj.da[k], traj.dda[k], None) for k in picks]
            out[f"{label}_{cut}"] = (robot.chain(cut), states)
    m = fourbar.model()
    fb = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    states = []
    for qa, dqa, ddqa in ((0.3, 2.0, -3.0), (1.1, -6.0, 25.0), (-0.7, 8.0, -40.0)):
        for up in (True, False):
            states.append((np.array([qa]), np.array([dqa]), np.array([ddqa]),
                           fourbar.guess(qa, up)))
    out["fourbar"] = (fb, states)
    rm = fr.model()
    rod_newton = noc.ClosedChain(rm, noc.find_closures(rm), fr.ACTUATED,
                                 q_reference=fr.closed_form(rm, np.array([0.4, 0.6])))
    rod_closed = noc.ClosedChain(rm, noc.find_closures(rm), fr.ACTUATED,
                                 completion=lambda s: fr.closed_form(rm, s))
    rod_states = [(np.array([0.4, 0.6]), np.array([0.7, -1.1]), np.array([-3.0, 5.0]), None),
                  (np.array([0.45, 0.5]), np.array([-2.0, 3.0]), np.array([30.0, -20.0]), None)]
    out["rod_newton"] = (rod_newton, rod_states)
    out["rod_closed"] = (rod_closed, rod_states)
    try:
        import example_robot_data as erd
    except ImportError:
        erd = None
    if erd is not None:
        import pinocchio as pin

        ur5 = erd.load("ur5").model
        names = list(ur5.names)[1:]
        ur = noc.ClosedChain(ur5, [], names)
        rng = np.random.default_rng(7)
        states = []
        for _ in range(3):
            q = pin.randomConfiguration(ur5)
            states.append((q, 3 * rng.standard_normal(ur5.nv), 10 * rng.standard_normal(ur5.nv),
                           None))
        out["ur5"] = (ur, states)
    return out


FRICTION = {"psp3": {"viscous": {"a1": 2.0, "b2": 0.7},
                     "coulomb": {"a3": 0.4, "b1": 0.3}},
            "fourbar": {"viscous": {"crank": 0.3, "knee": 0.2}, "coulomb": {"rocker": 0.5}},
            "rod": {"viscous": {"s1": 0.5, "slide": 0.2}, "coulomb": {"u_z": 0.1}},
            "ur5": {"viscous": {"elbow_joint": 0.3}, "coulomb": {"wrist_1_joint": 0.1}}}


def friction_for(name: str) -> noc.Friction:
    key = "psp3" if name.startswith(("psp3", "nonsym")) else name.split("_")[0]
    return noc.Friction(**FRICTION[key])


def record(name, chain, states) -> dict[str, np.ndarray]:
    data: dict[str, list] = {}

    def put(key, value):
        data.setdefault(key, []).append(np.asarray(value, dtype=float))

    fr_ = friction_for(name)
    for qa, dqa, ddqa, guess in states:
        res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, q_guess=guess)
        q, dq, ddq = res.q, res.dq, res.ddq
        put("q", q), put("dq", dq), put("ddq", ddq)
        put("tau_fast", res.tau_a), put("closure_forces", res.closure_forces)
        put("tau_noc", noc.inverse_dynamics(chain, qa, dqa, ddqa, method="noc", q_guess=guess))
        rf = noc.inverse_dynamics_result(chain, qa, dqa, ddqa, q_guess=guess, friction=fr_)
        put("tau_friction", rf.tau_a), put("closure_forces_friction", rf.closure_forces)
        put("tau_friction_noc", noc.inverse_dynamics(chain, qa, dqa, ddqa, method="noc",
                                                     q_guess=guess, friction=fr_))
        tau = res.tau_a
        put("fd_fast", noc.forward_dynamics(chain, qa, dqa, tau, q_guess=guess))
        put("fd_noc", noc.forward_dynamics(chain, qa, dqa, tau, method="noc", q_guess=guess))
        put("fd_friction", noc.forward_dynamics(chain, qa, dqa, tau, q_guess=guess,
                                                friction=fr_))
        jsm = noc.joint_space_model(chain, qa, dqa, q_guess=guess)
        put("I", jsm.I), put("C", jsm.C), put("tau_g", jsm.tau_g)
        put("L", noc.L(chain, q)), put("T", noc.T(chain, q)), put("K", noc.K(chain, q))
        put("M", noc.M(chain, q)), put("Omega", noc.Omega(chain, q, dq))
        put("w_g", noc.w_g(chain)), put("Phi", noc.Phi(chain, q))
        put("Phi_a", noc.Phi_a(chain, q)), put("Phi_u", noc.Phi_u(chain, q))
        put("drift", noc.drift(chain, q, dq)), put("Phi_dot", noc.Phi_dot(chain, q, dq))
        put("L_dot", noc.L_dot(chain, q, dq)), put("L_dot_dqa", noc.L_dot_dqa(chain, q, dq))
        put("K_dot", noc.K_dot(chain, q, dq)), put("twists", noc.twists(chain, q, dq))
        put("twist_rates", noc.twist_rates(chain, q, dq, ddq))
        put("cond", noc.complement(chain, q).condition_number)
    # the batch as one call (continuation along the batch where a guess is given)
    qa_b = np.array([s[0] for s in states])
    dqa_b = np.array([s[1] for s in states])
    ddqa_b = np.array([s[2] for s in states])
    if states[0][3] is None:
        put("batch_tau", noc.inverse_dynamics(chain, qa_b, dqa_b, ddqa_b))
        put("batch_fd", noc.forward_dynamics(chain, qa_b, dqa_b, np.array(data["tau_fast"])))
    return {f"{name}/{k}": np.array(v) for k, v in data.items()}


def main() -> None:
    out = {}
    for name, (chain, states) in chains().items():
        out.update(record(name, chain, states))
        out[f"{name}/qa"] = np.array([s[0] for s in states])
        out[f"{name}/dqa"] = np.array([s[1] for s in states])
        out[f"{name}/ddqa"] = np.array([s[2] for s in states])
        if states[0][3] is not None:
            out[f"{name}/q_guess"] = np.array([s[3] for s in states])
    np.savez_compressed(HERE / "reference.npz", **out)
    print(f"wrote {HERE / 'reference.npz'}: {len(out)} arrays")


if __name__ == "__main__":
    main()
