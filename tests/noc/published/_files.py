"""What the published-robot tests share: a robot folder read by Pinocchio and PyYAML alone
(the independent side), and a smooth motion of the motors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

import noc

#: our own mechanisms (URDF + closure YAML, MJCF)
MECHANISMS = Path(__file__).parents[1] / "fixtures" / "mechanisms"


def independent(folder: Path) -> tuple[pin.Model, list[tuple[str, str, str]], list[str]]:
    """The tree, closures (frame1, frame2, '3d' | '6d') and motors of ``folder``'s
    robot.urdf + robot.yaml, read by Pinocchio and PyYAML without noc."""
    model = pin.buildModelFromUrdf(str(folder / "robot.urdf"))
    spec = yaml.safe_load((folder / "robot.yaml").read_text())
    closures = [(a, b, kind) for (a, b), kind in zip(spec["closed_loop"], spec["type"],
                                                     strict=True)]
    return model, closures, list(spec["name_mot"])


def load(folder: Path) -> noc.ClosedChain:
    """The chain as a user loads it: no options."""
    return noc.chain_from_urdf(folder / "robot.urdf", closures=folder / "robot.yaml")


def smooth_motion(qa0: np.ndarray, n: int = 20, amplitude: float = 0.05,
                  duration: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """qa, dqa, ddqa, each (n, na): each motor oscillates about qa0 at its own frequency and
    phase, ``amplitude`` [rad or m], over ``duration`` [s]."""
    t = np.linspace(0.0, duration, n)[:, None]
    w = 2 * np.pi * (1.0 + 0.37 * np.arange(len(qa0))) / duration
    phase = 0.7 * np.arange(len(qa0))
    return (qa0 + amplitude * np.sin(w * t + phase), amplitude * w * np.cos(w * t + phase),
            -amplitude * w**2 * np.sin(w * t + phase))


def inward_motion(chain, n: int = 20, amplitude: float = 0.02, duration: float = 1.0
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """qa, dqa, ddqa, each (n, na): each motor leaves the reference pose and comes back,
    qa0 + s a (1 - cos(w t)) / 2, at its own frequency, toward the side s (+1 or -1) where
    ``chain.complete`` reaches qa0 + s a e_i on its own. The reference pose of a file whose
    motors' pose does not close is the closest closed pose, which lies where the motors'
    workspace ends (a fold: a motion of the motors away from it has no closed pose), so a
    motion about it must go inward. The side only chooses the motion; the judges do not use
    noc."""
    qa0 = chain.qa_of(chain.q_reference)
    signs = np.ones(chain.na)
    for i in range(chain.na):
        for side in (1.0, -1.0):
            step = np.zeros(chain.na)
            step[i] = side * amplitude
            try:
                chain.complete(qa0 + step)
            except noc.NocError:
                continue
            signs[i] = side
            break
    t = np.linspace(0.0, duration, n)[:, None]
    w = 2 * np.pi * (1.0 + 0.37 * np.arange(chain.na)) / duration
    a = 0.5 * amplitude * signs
    return qa0 + a * (1 - np.cos(w * t)), a * w * np.sin(w * t), a * w**2 * np.cos(w * t)
