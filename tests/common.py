"""Shared test data: a non-symmetric robot with a full platform inertia, and a relative error."""

from pathlib import Path

import numpy as np

from psp3_pin import Psp3Params

#: The repository's top folder, and the tests' data folder.
ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"

#: Rails at three radii and uneven angles, arms not 120 deg apart, other masses, full inertia.
NONSYM = Psp3Params(rail_radii=(0.17, 0.19, 0.2), rail_angles=(0.0, 2.0, 4.3),
                    arm_angles=(0.0, 2.2, 4.2), slider_mass=0.7, platform_mass=1.3,
                    platform_inertia=((6e-3, 4e-4, -2e-4), (4e-4, 5e-3, 3e-4),
                                      (-2e-4, 3e-4, 1.0e-2)))


def rel(a, b):
    """Largest difference relative to the largest reference value (at least 1)."""
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(b).max(), 1.0))


def one_line_error(capsys) -> str:
    """The one line a command wrote on stderr (no traceback, exactly one non-blank line)."""
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


def read_csv(path) -> tuple[list[str], np.ndarray]:
    """The header and the numbers of a CSV file written by a command."""
    import csv

    with open(path) as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)
