"""A Monte Carlo campaign: computed-torque control of uncertain robots, in chunks on Dask.

Each run draws a true robot (payload mass and offset, slider mass, joint friction), a start
error and a force disturbance from the distributions of a :class:`CampaignConfig`, and
simulates (:func:`noc.simulate.simulate`, eq. 33 with friction) the true robot under
:class:`psp3_pin.control.ComputedTorque` whose model is the nominal robot (compiled
:class:`psp3_pin.fast.FastDynamics`). The payload is a point mass at an offset from P in the
platform frame {T}, added to the Pinocchio model of the true robot (:func:`plant_chain`), so
that it also moves the platform's centre of mass, which :class:`Psp3Params` cannot.

The force disturbance is smooth and deterministic in time, as the integrator needs: on each leg
the sum of :data:`NOISE_TERMS` sinusoids of random frequencies in (0, bandwidth] and random
phases, of RMS ``force_noise`` [N] (:class:`Disturbance`).

A row per run: ``run``, the drawn values, ``peak_tracking_error`` = max_t |a_ref - a| and
``rms_tracking_error`` = sqrt(int |a_ref - a|^2 dt / T) [m] (Euclidean norm over the legs,
trapezoidal rule over the outputs), ``peak_force`` = max |tau_a| [N] (disturbance included),
``energy_residual`` = max_t |W - D - (E - E_0)| [J] (work, friction, energy: zero up to the
integrator's error), ``nfev`` and ``status`` (``ok`` or why the run failed).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

import noc
from noc.simulate import simulate

from ..control import ComputedTorque, InterpolatedMotion
from ..errors import InvalidParameter
from ..fast import FastDynamics
from ..model import Psp3Params
from ..robot import Psp3
from ..trajectories import Motion, from_csv, named
from .campaign_config import TRUE_KEYS, CampaignConfig, load_campaign
from .engine import chunks, run_job
from .metrics import status_of

__all__ = ["NOISE_TERMS", "OUTCOMES", "CampaignTask", "Disturbance", "campaign", "draw_runs",
           "plant_chain", "simulate_chunk"]

#: Sinusoids per leg in the force disturbance.
NOISE_TERMS = 8
#: The result columns of a run.
OUTCOMES = ("peak_tracking_error", "rms_tracking_error", "peak_force", "energy_residual",
            "nfev")
_INPUTS = (*TRUE_KEYS, "initial_error_1", "initial_error_2", "initial_error_3", "noise_seed")


@dataclass(frozen=True)
class Disturbance:
    """A smooth force disturbance d(t) [N], (3,): ``sum_k A sin(2 pi f_ik t + p_ik)``.

    Attributes:
        freq: frequencies (3, K) [Hz]; phase: (3, K) [rad]; amplitude: A [N].
    """

    freq: np.ndarray
    phase: np.ndarray
    amplitude: float

    @classmethod
    def draw(cls, seed: int, rms: float, bandwidth: float, terms: int = NOISE_TERMS
             ) -> Disturbance:
        """Random frequencies and phases (seeded) with RMS ``rms`` on each leg."""
        rng = np.random.default_rng(seed)
        freq = bandwidth * (1.0 - rng.random((3, terms)))  # in (0, bandwidth]
        return cls(freq, rng.uniform(0.0, 2.0 * math.pi, (3, terms)),
                   rms * math.sqrt(2.0 / terms))

    def __call__(self, t: float) -> np.ndarray:
        """d(t), (3,) [N]."""
        return self.amplitude * np.sin(2.0 * math.pi * self.freq * t + self.phase).sum(axis=1)


def plant_chain(params: Psp3Params, payload_mass: float, offset: np.ndarray
                ) -> noc.ClosedChain:
    """The spherical-cut chain of a robot carrying a point mass at ``offset`` in {T} [m].

    Raises:
        InvalidParameter: a negative or non-finite payload, or a non-finite offset.
    """
    offset = np.asarray(offset, dtype=float)
    if not (math.isfinite(payload_mass) and payload_mass >= 0.0) \
            or not np.all(np.isfinite(offset)):
        raise InvalidParameter("payload", (payload_mass, offset.tolist()),
                               "the mass must be >= 0 kg and the offset finite [m]")
    robot = Psp3(params)
    chain = robot.chain("spherical")
    if payload_mass == 0.0:
        return chain
    model = pin.Model(robot.model("spherical"))
    frame = model.frames[model.getFrameId("platform")]
    model.appendBodyToJoint(frame.parentJoint,
                            pin.Inertia(payload_mass, offset, np.zeros((3, 3))),
                            frame.placement)
    return noc.ClosedChain(model, robot.closures("spherical"), chain.actuated,
                           completion=chain.completion, q_reference=chain.q_reference)


@dataclass(frozen=True)
class CampaignTask:
    """What every chunk of a campaign needs (plain data: no robot or Pinocchio object).

    Attributes:
        config: the configuration.
        runs: the drawn inputs, column -> (runs,) array.
        reference: the CSV trajectory read on the client, or ``None`` for a named one.
    """

    config: CampaignConfig
    runs: dict[str, np.ndarray]
    reference: object = None


def draw_runs(config: CampaignConfig) -> dict[str, np.ndarray]:
    """The inputs of every run, drawn with the configuration's seed, column -> (runs,)."""
    rng = np.random.default_rng(config.seed)
    out = {key: config.distribution(key).draw(rng, config.runs) for key in TRUE_KEYS}
    for i in (1, 2, 3):
        out[f"initial_error_{i}"] = config.initial.draw(rng, config.runs)
    out["noise_seed"] = rng.integers(0, 2**31 - 1, config.runs)
    return out


def _motion(task: CampaignTask, nominal: Psp3Params) -> Motion:
    if task.reference is not None:
        return InterpolatedMotion(task.reference)
    return named(task.config.trajectory, nominal)


def simulate_run(task: CampaignTask, k: int, fast: FastDynamics, motion: Motion
                 ) -> dict[str, object]:
    """The outcome of run ``k`` (run on a worker); a failure is a status, never raised."""
    cfg, r = task.config, {key: task.runs[key][k] for key in _INPUTS}
    try:
        true = fast.params.replace(slider_mass=float(r["slider_mass"]))
        for key in ("viscous", "coulomb"):
            if not r[key] >= 0.0:
                raise InvalidParameter(key, float(r[key]), "friction must be >= 0")
        plant = plant_chain(true, float(r["payload_mass"]), np.array(
            [r["payload_offset_x"], r["payload_offset_y"], r["payload_offset_z"]]))
        joints = plant.actuated
        friction = noc.Friction(viscous=dict.fromkeys(joints, float(r["viscous"])),
                                coulomb=dict.fromkeys(joints, float(r["coulomb"])),
                                coulomb_velocity=cfg.coulomb_velocity)
        controller = ComputedTorque(plant, motion, cfg.kp, cfg.kd, inverse=fast.inverse)
        noise = Disturbance.draw(int(r["noise_seed"]), cfg.force_noise, cfg.noise_bandwidth)
        a0, da0, _ = motion.state(0.0)
        e0 = np.array([r[f"initial_error_{i}"] for i in (1, 2, 3)], dtype=float)
        t = np.linspace(0.0, cfg.duration, cfg.outputs)
        res = simulate(plant, a0 + e0, da0, (0.0, cfg.duration),
                       lambda s, qa, dqa: controller(s, qa, dqa) + noise(s), t_eval=t,
                       rtol=cfg.rtol, atol=cfg.atol, friction=friction)
        err = np.linalg.norm(motion.evaluate(res.t).a - res.qa, axis=1)
        return {"peak_tracking_error": float(err.max()),
                "rms_tracking_error": float(np.sqrt(np.trapezoid(err**2, res.t)
                                                    / cfg.duration)),
                "peak_force": float(np.abs(res.tau_a).max()),
                "energy_residual": float(np.abs(res.energy_balance).max()),
                "nfev": float(res.nfev), "status": "ok"}
    except noc.NocError as exc:
        return {**dict.fromkeys(OUTCOMES, math.nan), "status": status_of(exc)}


def simulate_chunk(task: CampaignTask, start: int, stop: int):
    """The rows of runs ``start .. stop - 1`` (run on a worker): a ``pandas.DataFrame``."""
    import pandas as pd

    nominal = Psp3Params()
    fast, motion = FastDynamics(nominal), _motion(task, nominal)
    records = []
    for k in range(start, stop):
        inputs = {key: task.runs[key][k].item() for key in _INPUTS}
        records.append({"run": k, **inputs, **simulate_run(task, k, fast, motion)})
    return pd.DataFrame.from_records(records, columns=["run", *_INPUTS, *OUTCOMES, "status"])


def campaign(config: CampaignConfig | str | Path, client=None, *,
             output: str | Path | None = None, resume: bool = False, force: bool = False,
             scheduler: str | None = None, workers: int | None = None,
             progress: Callable[[int], None] | None = None,
             echo: Callable[[str], None] | None = None):
    """Run a campaign; returns its table (a ``pandas.DataFrame``, one row per run).

    Arguments, folder rules and errors as :func:`psp3_pin.sweep.run`.
    """
    if not isinstance(config, CampaignConfig):
        config = load_campaign(config)
    reference = from_csv(config.trajectory) if Path(config.trajectory).is_file() else None
    task = CampaignTask(config, draw_runs(config), reference)
    return run_job(simulate_chunk, task, chunks(config.runs, config.chunk_size),
                   config.canonical(), csv=config.csv, workers=workers or config.workers,
                   client=client, output=output, resume=resume, force=force,
                   scheduler=scheduler, progress=progress, echo=echo,
                   extra=("histograms.png",))
