"""The 3-PSP robot: one object for its model, closed-form kinematics and closed chain.

``Psp3(params)`` builds the URDF of any cut from the xacro, the Pinocchio model and its loop
closures, and joins them to the closed-form kinematics of :mod:`psp3_pin.kinematics`. Joint
values follow by name: a_i from the actuated positions, theta_i, phi_i, lambda_i from the
platform's angles (every collar has the platform's orientation, so every spherical joint has the
same angles), b_i from the arm lengths, and in the floating cut the free-flyer ``platform_free``
from the platform's pose. ``chain(cut)`` gives the generic :class:`noc.ClosedChain` with this
closed form as its completion.

The free-flyer (Pinocchio's ``JointModelFreeFlyer``, nq = 7, nv = 6) has, with P the platform
centre, R its orientation ({T} to {B}) and omega its angular velocity in {B}:

* q = [P; quat(R)], the quaternion as Pinocchio stores it, (x, y, z, w), here with w >= 0;
* dq = [v; w] = [R^T dP; R^T omega], the platform's spatial velocity in its own frame {T}
  (``pin.difference`` / ``pin.integrate`` use this tangent: q(t + h) = q(t) exp6(h dq) + O(h^2));
* ddq = d/dt [v; w] = [R^T ddP - w x v; R^T domega]: since dR/dt = R [w]x, the derivative of
  R^T dP is R^T ddP - [w]x R^T dP, and that of R^T omega is R^T domega - w x w = R^T domega.
  The linear part is Pinocchio's spatial acceleration of the origin P, not the classical ddP.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import noc
from noc.validation import as_batch

from . import kinematics as kin
from ._quaternion import _quaternion, _quaternions
from .errors import InvalidParameter
from .model.builder import BuiltModel, build_model
from .model.cuts import ACTUATED, FREE_FLYER, check_cut
from .model.params import Psp3Params

__all__ = ["ACTUATED", "FREE_FLYER", "Psp3"]

class Psp3:
    """The 3-PSP parallel manipulator.

    Args:
        params: the robot's parameters; default the paper's numerical example.

    Raises:
        InvalidParameter: the parameters are invalid, or the home pose is not assembled.
    """

    actuated_joints = ACTUATED

    def __init__(self, params: Psp3Params | None = None):
        if params is not None and not isinstance(params, Psp3Params):
            raise InvalidParameter("params", params, "expected a Psp3Params")
        self.params = params or Psp3Params()
        try:
            self.home = kin.direct_kinematics(self.params, np.array(self.params.home_a))
        except noc.NocError as exc:
            raise InvalidParameter("home_a", self.params.home_a,
                                   f"the home pose must be inside the workspace ({exc})") from None
        self._chains: dict[str, noc.ClosedChain] = {}
        self._indices: dict[str, dict[str, tuple[int, int, int, int]]] = {}
        self._sources: dict[object, np.ndarray] = {}
        self._kernel: tuple | None = None

    # ------------------------------------------------------------------------ models

    def built(self, cut: str = "spherical") -> BuiltModel:
        """The URDF, Pinocchio models and closures of a cut (cached; do not mutate)."""
        return build_model(self.params, check_cut(cut))

    def urdf(self, cut: str = "spherical") -> str:
        """The URDF text of a cut for these parameters."""
        return self.built(cut).urdf

    def model(self, cut: str = "spherical") -> pin.Model:
        """The Pinocchio model (open tree) of a cut. Shared and cached: copy before changing."""
        return self.built(cut).model

    def closures(self, cut: str = "spherical") -> tuple[noc.Closure, ...]:
        """The loop closures of a cut: 2 points, 2 welds or 3 points (floating)."""
        return self.built(cut).closures

    def chain(self, cut: str = "spherical") -> noc.ClosedChain:
        """The closed chain of a cut, with the closed-form completion of q from a.

        The chain is cached per cut. Its ``q_reference`` is the home configuration. The actuated
        joints are a1, a2, a3 in every cut (the floating cut's nq = 13, nv = 12).
        """
        check_cut(cut)
        if cut not in self._chains:
            built = self.built(cut)
            self._chains[cut] = noc.ClosedChain(
                built.model, built.closures, ACTUATED,
                completion=_CutCompletion(self, cut),
                q_reference=self.configuration(np.array(self.params.home_a), cut))
        return self._chains[cut]

    def _complete(self, a: np.ndarray, cut: str) -> np.ndarray:
        """The configuration q (nq,) of one sample, by the compiled direct kinematics.

        The same numbers as :meth:`configuration` (tested); a sample the compiled kernel
        refuses goes through :meth:`configuration`, which raises the documented error. One
        buffer holds [a (3), the kernel's pose (18), the quaternion (4)], so that q is one
        gather from it (this runs once per sample of every generic noc call).
        """
        if self._kernel is None:
            from .fast.kernels import load
            from .fast.layout import buffers, pack

            buf = np.zeros(25)
            self._kernel = (load("_pose").pose_batch, pack(self.params), buffers()[0],
                            buf, buf[0:3].reshape(1, 3), buf[3:21].reshape(1, 18))
        pose_batch, par, work, buf, a1, out = self._kernel
        buf[0:3] = a
        if pose_batch(par, a1, out, work, True) >= 0:
            return self.configuration(a, cut)
        if cut == "floating":
            buf[21:25] = _quaternion(out[0, 3:12].tolist())
        return buf[self._gather(cut)]

    def _complete_batch(self, a: np.ndarray, cut: str) -> np.ndarray | None:
        """The configurations Q (N, nq) of N samples a (N, 3) in one kernel call, or None.

        The same numbers as :meth:`_complete` row by row (tested; the floating cut's
        quaternions by the compiled ``quaternion_rows``, :func:`_quaternion`'s arithmetic).
        None (the caller then completes sample by sample, and reports what fails) if a sample
        fails.
        """
        from .fast.kernels import load

        self._complete(np.asarray(a[0], dtype=float), cut)  # loads the kernel
        pose_batch, par, work = self._kernel[:3]  # type: ignore[index]
        n = a.shape[0]
        buf = np.zeros((n, 25))
        buf[:, 0:3] = a
        out = np.empty((n, 18))
        if pose_batch(par, np.ascontiguousarray(buf[:, 0:3]), out, work, True) >= 0:
            return None
        buf[:, 3:21] = out
        if cut == "floating":  # the quaternions of R = out[:, 3:12] into buf[:, 21:25]
            load("_pose").quaternion_rows(out, 3, buf, 21)
        return buf[:, self._gather(cut)]

    def _gather(self, cut: str) -> np.ndarray:
        """For each entry of q, its index in the buffer of :meth:`_complete`."""
        key = ("gather", cut)
        if key not in self._sources:
            # [a, angles, b, P, quaternion] (the order of _source) -> [a, pose (P, R, b,
            # angles), quaternion] (the kernel's)
            lut = np.array([0, 1, 2, 18, 19, 20, 15, 16, 17, 3, 4, 5, 21, 22, 23, 24])
            self._sources[key] = lut[self._source(cut)]  # type: ignore[index]
        return self._sources[key]  # type: ignore[index]

    def _source(self, cut: str) -> np.ndarray:
        """For each entry of q, its index in [a (3), angles (3), b (3), P (3), quaternion (4)]."""
        if cut not in self._sources:
            perm = np.empty(self.model(cut).nq, dtype=int)
            for name, (iq, _, nq, _) in self._index(cut).items():
                if name == FREE_FLYER:
                    perm[iq:iq + nq] = np.arange(9, 16)
                    continue
                leg = int(name[-1]) - 1
                perm[iq] = {"a": leg, "theta": 3, "phi": 4, "lambda": 5, "b": 6 + leg}[name[:-1]]
            self._sources[cut] = perm
        return self._sources[cut]

    def _index(self, cut: str) -> dict[str, tuple[int, int, int, int]]:
        """Joint name -> (idx_q, idx_v, nq, nv) in the model of a cut (cached per cut)."""
        if cut not in self._indices:
            m = self.model(cut)
            self._indices[cut] = {
                m.names[j]: (m.joints[j].idx_q, m.joints[j].idx_v, m.joints[j].nq,
                             m.joints[j].nv)
                for j in range(1, m.njoints)}
        return self._indices[cut]

    # ------------------------------------------------------------------------ kinematics

    def direct_kinematics(self, a: np.ndarray, *, check_limits: bool = True) -> kin.Pose:
        """The pose for actuated positions a, (3,) or (N, 3) [m]; closed form, unique.

        Raises:
            ShapeError: a of the wrong shape or not finite.
            WorkspaceError: no assembly, or a joint limit exceeded (names the sample).
        """
        return kin.direct_kinematics(self.params, a, check_limits=check_limits)

    def inverse_kinematics(self, z: object, theta: object, phi: object, *,
                           check_limits: bool = True) -> kin.Pose:
        """The pose (with a and the parasitic x, y, lambda) for z [m], theta, phi [rad].

        Raises:
            ShapeError, WorkspaceError: as :meth:`direct_kinematics`.
        """
        return kin.inverse_kinematics(self.params, z, theta, phi, check_limits=check_limits)

    def inverse_kinematics_position(self, x: float, y: float, z: float) -> list[kin.Pose]:
        """All poses that put P at (x, y, z) [m] in {B} within the workspace (may be empty)."""
        return kin.inverse_kinematics_position(self.params, x, y, z)

    def joint_values(self, pose: kin.Pose) -> dict[str, np.ndarray]:
        """Configuration of every joint of every cut for a pose (a superset of each cut).

        Returns:
            joint name -> value: (...) for the one-dof joints [m, rad]; (..., 7) for the
            floating cut's free-flyer ``platform_free``, [P; quaternion (x, y, z, w) of R] with
            P in {B} [m] (see the module docstring).
        """
        return self._joint_values(pose, with_free_flyer=True)

    @staticmethod
    def _joint_values(pose: kin.Pose, with_free_flyer: bool) -> dict[str, np.ndarray]:
        values = _by_joint(pose.a, pose.angles, pose.b)
        if with_free_flyer:
            values[FREE_FLYER] = np.concatenate(
                [pose.position, _quaternions(pose.rotation)], axis=-1)
        return values

    def _pack(self, values: dict[str, np.ndarray], cut: str, velocity: bool) -> np.ndarray:
        """Joint values by name into q (nq) or a tangent vector dq, ddq (nv), batched."""
        index = self._index(cut)
        m = self.model(cut)
        size = m.nv if velocity else m.nq
        batch = np.shape(values["a1"])
        out = np.zeros((*batch, size))
        for name, (iq, iv, nq, nv) in index.items():
            start, n = (iv, nv) if velocity else (iq, nq)
            out[..., start:start + n] = np.reshape(values[name], (*batch, n))
        return out

    def configuration(self, a: np.ndarray, cut: str = "spherical") -> np.ndarray:
        """The full Pinocchio configuration q for actuated positions a.

        Args:
            a: actuated positions, (3,) or (N, 3) [m].
            cut: ``"spherical"`` (nq = 9), ``"platform"`` (nq = 15) or ``"floating"``
                (nq = 13: the free-flyer has 7 entries, see the module docstring).

        Returns:
            q, (nq,) or (N, nq), in the model's joint order (map by name: ``model.names``).

        Raises:
            InvalidParameter: an unknown cut. ShapeError, WorkspaceError: as
            :meth:`direct_kinematics`.
        """
        check_cut(cut)
        values = self._joint_values(self.direct_kinematics(a), cut == "floating")
        return self._pack(values, cut, velocity=False)

    def state(self, a: np.ndarray, da: np.ndarray, dda: np.ndarray | None = None,
              cut: str = "spherical") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Full q, dq, ddq of a cut from the actuated a, da, dda (closed form).

        Args:
            a, da, dda: actuated positions [m], velocities [m/s], accelerations [m/s^2],
                (3,) or (N, 3); dda defaults to zero.
            cut: the cut.

        Returns:
            q (nq,), dq (nv,), ddq (nv,), with a leading batch axis if a has one. In the
            floating cut the free-flyer's dq, ddq are in the platform frame {T} (the module
            docstring gives the formulas); every other entry is the joint's time derivative.
        """
        check_cut(cut)
        pose = self.direct_kinematics(a)
        rates = kin.rates_from_actuated(self.params, pose, da, dda)
        q = self._pack(self._joint_values(pose, cut == "floating"), cut, velocity=False)
        dq_values = _by_joint(rates.da, rates.angle_rates, rates.db)
        ddq_values = _by_joint(rates.dda, rates.angle_accelerations, rates.ddb)
        if cut == "floating":
            dq_values[FREE_FLYER], ddq_values[FREE_FLYER] = _free_flyer_rates(pose, rates)
        dq = self._pack(dq_values, cut, velocity=True)
        ddq = self._pack(ddq_values, cut, velocity=True)
        return q, dq, ddq

    def velocity(self, a: np.ndarray, da: np.ndarray, cut: str = "spherical") -> np.ndarray:
        """Full dq of a cut from a, da: (nv,) or (N, nv)."""
        return self.state(a, da, None, cut)[1]

    def acceleration(self, a: np.ndarray, da: np.ndarray, dda: np.ndarray,
                     cut: str = "spherical") -> np.ndarray:
        """Full ddq of a cut from a, da, dda: (nv,) or (N, nv)."""
        return self.state(a, da, dda, cut)[2]

    def closure_residual(self, q: np.ndarray, cut: str = "spherical") -> np.ndarray:
        """Norm of the loop-closure residual evaluated by Pinocchio, () or (N,) [m, rad]."""
        chain = self.chain(cut)
        qb, single = as_batch(q, chain.nq, "q")
        res = np.array([np.linalg.norm(chain.residual(qk)) for qk in qb])
        return res[0] if single else res

    def __repr__(self) -> str:
        return f"Psp3({self.params!r})"


def _free_flyer_rates(pose: kin.Pose, rates: kin.PoseRates) -> tuple[np.ndarray, np.ndarray]:
    """The free-flyer's dq = [R^T dP; R^T omega] and ddq = [R^T ddP - w x v; R^T domega].

    Returns:
        (..., 6) each: the platform's spatial velocity in {T} [m/s, rad/s] and its time
        derivative [m/s^2, rad/s^2], batched like the pose.
    """
    rt = np.swapaxes(pose.rotation, -1, -2)

    def local(x: np.ndarray) -> np.ndarray:
        return np.einsum("...ij,...j->...i", rt, x)

    v, w = local(rates.velocity), local(rates.angular_velocity)
    dv = local(rates.acceleration) - np.cross(w, v)
    dw = local(rates.angular_acceleration)
    return np.concatenate([v, w], axis=-1), np.concatenate([dv, dw], axis=-1)


def _by_joint(a: np.ndarray, angles: np.ndarray, b: np.ndarray) -> dict[str, np.ndarray]:
    values = {}
    for i in range(3):
        values[f"a{i + 1}"] = a[..., i]
        values[f"theta{i + 1}"] = angles[..., 0]
        values[f"phi{i + 1}"] = angles[..., 1]
        values[f"lambda{i + 1}"] = angles[..., 2]
        values[f"b{i + 1}"] = b[..., i]
    return values


class _CutCompletion:
    """The closed form of one cut as a chain's completion: one sample, or a batch.

    ``completion(a)``: q (nq,) of a (3,); ``completion.batch(A)``: Q (N, nq) of A (N, 3), or
    None (the optional vectorised form of :data:`noc.Completion`).
    """

    def __init__(self, robot: Psp3, cut: str) -> None:
        self._robot, self._cut = robot, cut
        self._native: tuple[int, np.ndarray, object] | None = None

    def __call__(self, a: np.ndarray) -> np.ndarray:
        return self._robot._complete(a, self._cut)

    def batch(self, a: np.ndarray) -> np.ndarray | None:
        """Q (N, nq) of validated A (N, 3) [m], or None: complete them one by one."""
        return self._robot._complete_batch(a, self._cut)

    @property
    def native(self) -> tuple[int, np.ndarray, object]:
        """The closed form as a compiled C function for ``noc``'s kernel.

        The optional ``native`` of :data:`noc.Completion`: (its address, its context, the
        object that owns its code). The same q as ``completion(a)``, bit for bit (tested).
        """
        if self._native is None:
            from .fast.kernels import load
            from .fast.layout import pack

            function = load("_pose").complete_native
            gather = self._robot._gather(self._cut).astype(float)
            par = pack(self._robot.params)
            head = [len(gather), float(self._cut == "floating"), len(par)]
            self._native = (function.address, np.concatenate([head, par, gather]), function)
        return self._native
