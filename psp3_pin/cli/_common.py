"""What every ``psp3`` command shares (private).

Number options, ``--param``, outputs, sizes, trajectories, progress bars and signals: one
owner for each rule of the command line, so that the commands cannot drift apart:

- numbers on the command line are plain decimals within documented bounds (:func:`number`);
  ``1_0``, ``nan`` and ``inf`` are refused;
- ``--param NAME=VALUE`` takes angles in degrees (:func:`params`);
- outputs are regular files, never an input nor another output of the same command, and an
  existing file is only replaced with ``--force`` (:func:`outputs`, :mod:`psp3_pin._io`);
- a run that would not fit in the memory is refused before it starts (:func:`check_memory`);
- SIGTERM and SIGHUP end a command like Ctrl-C, so its temporary files are removed
  (:func:`terminate_as_interrupt`).

The generic rules (outputs, signals, progress bars, the memory check) are those of the
``noc`` command too: :mod:`noc.cli.output`, :mod:`noc.cli.signals` and
:mod:`noc.cli.resources`, re-exported here.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from noc.cli.resources import Progress, available_memory, check_memory
from noc.cli.signals import Terminated, terminate_as_interrupt

from .._io import check_distinct, check_writable, short
from ..errors import UsageError
from ..model import Psp3Params
from ._overrides import params_from_overrides

__all__ = ["ANGLE", "LENGTH", "MAX_SAMPLES", "CheckFailed", "Progress", "Terminated",
           "add_common", "available_memory", "check_memory",
           "image_output", "load_trajectory", "number", "outputs", "params", "samples_option",
           "terminate_as_interrupt"]

#: The most samples a command accepts, whatever the memory.
MAX_SAMPLES = 100_000_000
#: Memory a command needs per trajectory sample, an upper estimate [bytes]: the trajectory,
#: the forces, the pose and the flags (about 30 floats), and the CSV text of one chunk.
BYTES_PER_SAMPLE = 600
#: Samples per chunk when a named trajectory is sampled.
TRAJECTORY_CHUNK = 20_000


class CheckFailed(UsageError):
    """An independent check of a run failed (exit status 1)."""


# ---------------------------------------------------------------------------- numbers


def number(low: float = -math.inf, high: float = math.inf, *, low_open: bool = False,
           high_open: bool = False, unit: str = "") -> Callable[[str], float]:
    """An argparse ``type`` for a plain decimal number within [low, high].

    ``(`` / ``)`` bounds with ``low_open`` / ``high_open``. The error names the valid range
    and the unit.
    """
    lb, hb = ("(" if low_open else "["), (")" if high_open else "]")
    valid = f"a number in {lb}{low:g}, {high:g}{hb}" + (f" {unit}" if unit else "")

    def parse(text: str) -> float:
        word = text.strip()
        if "_" in word:
            raise argparse.ArgumentTypeError(f"{text!r}: write the number plainly, without "
                                             "'_'")
        try:
            value = float(word)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{short(text, 40)!r} is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{short(text, 40)}: expected a finite number")
        inside = (value > low if low_open else value >= low) and \
                 (value < high if high_open else value <= high)
        if not inside:
            raise argparse.ArgumentTypeError(f"{short(text, 40)}: expected {valid}")
        return value

    parse.__name__ = "number"  # argparse names the type in its messages
    return parse


#: argparse types of plain lengths [m] and angles [deg] of the kinematics commands.
LENGTH = number(-1e3, 1e3, unit="m")
ANGLE = number(-360.0, 360.0, unit="deg")


def integer(low: int, high: int) -> Callable[[str], int]:
    """An argparse ``type`` for a plain integer within [low, high]."""

    def parse(text: str) -> int:
        word = text.strip()
        if "_" in word or not word.lstrip("+-").isdigit():
            raise argparse.ArgumentTypeError(f"{short(text, 40)!r} is not a plain integer")
        if len(word) > 30 or not low <= int(word) <= high:
            raise argparse.ArgumentTypeError(f"{short(text, 40)}: expected an integer of at "
                                             f"least {low:,} and at most {high:,}")
        return int(word)

    parse.__name__ = "integer"
    return parse


def samples_option(p: argparse.ArgumentParser, default_text: str, low: int = 3) -> None:
    """Add ``--samples`` (an integer in [low, :data:`MAX_SAMPLES`])."""
    p.add_argument("--samples", type=integer(low, MAX_SAMPLES),
                   help=f"number of time samples ({default_text}; at most {MAX_SAMPLES:,})")


def add_common(p: argparse.ArgumentParser) -> None:
    """Options every command takes: ``--debug`` (also after the command's name)."""
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                   help="show tracebacks on errors")


# ---------------------------------------------------------------------------- parameters


def params(overrides: Sequence[str] | None) -> Psp3Params:
    """The robot of ``--param NAME=VALUE`` overrides; angles in degrees."""
    pairs = {}
    for item in overrides or []:
        if "=" not in item:
            raise UsageError(f"--param expects name=value; got {short(item, 60)!r} (e.g. "
                             "slider_mass=0.7)")
        key, value = item.split("=", 1)
        pairs[key.strip()] = value.strip()
    return params_from_overrides(pairs, degrees=True)


# ---------------------------------------------------------------------------- outputs


def image_output(path: str | None, force: bool) -> Path | None:
    """A figure output: an image suffix, and writable (see :func:`check_writable`)."""
    if path is None:
        return None
    from ..viz.plots import check_image_path

    return check_writable(check_image_path(path), force)


def outputs(inputs: Mapping[str, str | None], files: Mapping[str, str | None], force: bool,
            images: Sequence[str] = (), suffixes: Mapping[str, Sequence[str]] | None = None
            ) -> dict[str, Path | None]:
    """Validate every output of a command before any work, in one place.

    Args:
        inputs: option -> input path or name (``--trajectory seed`` is not a file).
        files: option -> output path, or ``None`` when not given.
        force: ``--force``.
        images: the options of ``files`` that are figures (their suffix is checked).
        suffixes: option -> the suffixes it accepts (e.g. ``{"--html": (".html",)}``).

    Returns:
        option -> the checked output path (or ``None``).

    Raises:
        UsageError, OutputExists, Psp3Error: as :func:`check_writable` and
            :func:`check_distinct`, and for a wrong suffix.
    """
    for option, wanted in (suffixes or {}).items():
        path = files.get(option)
        if path is not None and Path(path).suffix.lower() not in wanted:
            raise UsageError(f"{option} {short(path)}: the file must end in "
                             + " or ".join(wanted))
    checked: dict[str, Path | None] = {}
    for option, path in files.items():
        if path is None:
            checked[option] = None
        elif option in images:
            checked[option] = image_output(path, force)
        else:
            checked[option] = check_writable(path, force)
    check_distinct(inputs, files)
    return checked


# ---------------------------------------------------------------------------- trajectories


def load_trajectory(name: str, params_: Psp3Params, samples: int | None,
                    smoothing: float | str | None = None, default_samples: int = 2001,
                    progress: Callable[[int], None] | None = None):
    """A named trajectory sampled (in chunks, memory checked), or a CSV file read.

    ``progress`` receives the number of samples done after each chunk of a named trajectory.
    """
    from .. import trajectories

    if name in trajectories.NAMES:
        n = samples or default_samples
        check_memory(n, BYTES_PER_SAMPLE, "samples")
        motion = trajectories.named(name, params_)
        t = np.linspace(0.0, motion.duration, n)
        a, da, dda = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        for start in range(0, n, TRAJECTORY_CHUNK):
            sl = slice(start, min(start + TRAJECTORY_CHUNK, n))
            part = motion.evaluate(t[sl])
            a[sl], da[sl], dda[sl] = part.a, part.da, part.dda
            if progress is not None:
                progress(sl.stop - sl.start)
        return trajectories.Trajectory(t, a, da, dda, motion.name)
    path = Path(name)
    if path.is_dir():
        raise UsageError(f"--trajectory {short(name)} is a directory; give a CSV file")
    if not path.exists():
        raise UsageError(f"--trajectory {short(name)!r} is neither "
                         + ", ".join(trajectories.NAMES) + " nor an existing CSV file")
    if samples is not None:
        raise UsageError("--samples applies to " + " and ".join(trajectories.NAMES)
                         + ", not to a CSV file")
    return trajectories.from_csv(path, smoothing=smoothing)

