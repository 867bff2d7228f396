"""Today's results, kept: every noc output equals the one recorded before the per-sample state.

``tests/data/reference.npz`` was written by ``tests/data/make_reference.py`` on the code before
the per-sample state :class:`noc.State` (commit 8414c64: SVD pseudo-inverse, Newton polishing,
one Pinocchio pass per function). It holds, for every cut of the 3-PSP (the paper's robot and a
non-symmetric one), the four-bar in both assembly modes, the floating rod (Newton and closed
form) and the UR5, at aggressive states: q, dq, ddq, both inverse-dynamics methods with and
without friction, the closure forces, both forward dynamics, the joint-space model, and Phi,
L, K, T, M, Omega, w_g, the drift and the rates. The new code must reproduce every one to
1e-12 relative to the largest entry (at least 1), which is how the issue states "equal to
today's".
"""


import floatingrod as fr
import fourbar
import numpy as np
import pytest
from common import DATA

import noc

REF = np.load(DATA / "reference.npz")
NAMES = sorted({k.split("/")[0] for k in REF.files})
TOL = 1e-12


def rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.abs(a - b).max(initial=0.0) / max(np.abs(b).max(initial=0.0), 1.0))


_CACHE: dict[str, noc.ClosedChain] = {}


def make_chain(name: str) -> noc.ClosedChain:
    if name in _CACHE:
        return _CACHE[name]
    if name.startswith(("psp3", "nonsym")):
        from common import NONSYM

        from psp3_pin import Psp3

        label, cut = name.split("_")
        robot = Psp3() if label == "psp3" else Psp3(NONSYM)
        chain = robot.chain(cut)
    elif name == "fourbar":
        m = fourbar.model()
        chain = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    elif name == "rod_newton":
        m = fr.model()
        chain = noc.ClosedChain(m, noc.find_closures(m), fr.ACTUATED,
                                q_reference=fr.closed_form(m, np.array([0.4, 0.6])))
    elif name == "rod_closed":
        m = fr.model()
        chain = noc.ClosedChain(m, noc.find_closures(m), fr.ACTUATED,
                                completion=lambda s: fr.closed_form(m, s))
    else:
        erd = pytest.importorskip("example_robot_data")
        ur5 = erd.load("ur5").model
        chain = noc.ClosedChain(ur5, [], list(ur5.names)[1:])
    _CACHE[name] = chain
    return chain


def friction_for(name: str) -> noc.Friction:
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "make_reference", DATA / "make_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.friction_for(name)


@pytest.mark.parametrize("name", NAMES)
def test_every_output_equals_todays(name):
    chain = make_chain(name)
    get = lambda key: REF[f"{name}/{key}"]  # noqa: E731
    qa, dqa, ddqa = get("qa"), get("dqa"), get("ddqa")
    guesses = get("q_guess") if f"{name}/q_guess" in REF.files else [None] * len(qa)
    fric = friction_for(name)
    worst: dict[str, float] = {}

    def check(key, k, value):
        worst[key] = max(worst.get(key, 0.0), rel(value, get(key)[k]))

    for k, guess in enumerate(guesses):
        res = noc.inverse_dynamics_result(chain, qa[k], dqa[k], ddqa[k], q_guess=guess)
        q, dq, ddq = res.q, res.dq, res.ddq
        check("q", k, q), check("dq", k, dq), check("ddq", k, ddq)
        check("tau_fast", k, res.tau_a), check("closure_forces", k, res.closure_forces)
        check("tau_noc", k, noc.inverse_dynamics(chain, qa[k], dqa[k], ddqa[k], method="noc",
                                                 q_guess=guess))
        rf = noc.inverse_dynamics_result(chain, qa[k], dqa[k], ddqa[k], q_guess=guess,
                                         friction=fric)
        check("tau_friction", k, rf.tau_a)
        check("closure_forces_friction", k, rf.closure_forces)
        check("tau_friction_noc", k, noc.inverse_dynamics(
            chain, qa[k], dqa[k], ddqa[k], method="noc", q_guess=guess, friction=fric))
        tau = get("tau_fast")[k]
        check("fd_fast", k, noc.forward_dynamics(chain, qa[k], dqa[k], tau, q_guess=guess))
        check("fd_noc", k, noc.forward_dynamics(chain, qa[k], dqa[k], tau, method="noc",
                                                q_guess=guess))
        check("fd_friction", k, noc.forward_dynamics(chain, qa[k], dqa[k], tau, q_guess=guess,
                                                     friction=fric))
        jsm = noc.joint_space_model(chain, qa[k], dqa[k], q_guess=guess)
        check("I", k, jsm.I), check("C", k, jsm.C), check("tau_g", k, jsm.tau_g)
        check("L", k, noc.L(chain, q)), check("T", k, noc.T(chain, q))
        check("K", k, noc.K(chain, q)), check("M", k, noc.M(chain, q))
        check("Omega", k, noc.Omega(chain, q, dq)), check("w_g", k, noc.w_g(chain))
        check("Phi", k, noc.Phi(chain, q)), check("Phi_a", k, noc.Phi_a(chain, q))
        check("Phi_u", k, noc.Phi_u(chain, q)), check("drift", k, noc.drift(chain, q, dq))
        check("Phi_dot", k, noc.Phi_dot(chain, q, dq)), check("L_dot", k, noc.L_dot(chain, q, dq))
        check("L_dot_dqa", k, noc.L_dot_dqa(chain, q, dq))
        check("K_dot", k, noc.K_dot(chain, q, dq)), check("twists", k, noc.twists(chain, q, dq))
        check("twist_rates", k, noc.twist_rates(chain, q, dq, ddq))
    if guesses[0] is None:
        worst["batch_tau"] = rel(noc.inverse_dynamics(chain, qa, dqa, ddqa), get("batch_tau")[0])
        worst["batch_fd"] = rel(noc.forward_dynamics(chain, qa, dqa, get("tau_fast")),
                                get("batch_fd")[0])
    bad = {k: v for k, v in worst.items() if not v <= TOL}
    assert not bad, bad
