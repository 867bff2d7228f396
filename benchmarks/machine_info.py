"""What a benchmark ran on: the processor, the cores and the versions (benchmarks/*.py)."""

from __future__ import annotations

import os
import platform
from pathlib import Path

import numpy as np
import pinocchio as pin


def machine() -> dict:
    """What the numbers were measured on."""
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "pinocchio": pin.__version__, "numpy": np.__version__, "numba": numba.__version__,
            "platform": platform.platform()}
