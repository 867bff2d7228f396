"""Benchmark of the identification (issue 25): noc.identify on 10^4 and 10^5 samples.

Positions only (the derivatives from the GCV smoothing spline), friction, the 3-PSP's floating
cut, a multi-sine about the home pose sampled at 1 kHz with exact forces: the whole of what
``psp3 identify`` computes before its report, as wall time [s], with the peak of the memory
that Python allocates (``tracemalloc``) per sample, which must not grow with N. The targets:
at most 5 s for 10^4 samples and 30 s for 10^5. ``benchmarks/run.py`` calls :func:`rows`;
``python benchmarks/identification.py`` prints them alone.
"""

from __future__ import annotations

import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import noc  # noqa: E402
from psp3_pin import Psp3  # noqa: E402

#: Wall-time targets [s] by number of samples.
TARGETS = {10_000: 5.0, 100_000: 30.0}


def data(n: int):
    """t (n,), positions (n, 3), forces (n, 3) of the nominal floating-cut 3-PSP."""
    chain = Psp3().chain("floating")
    t = np.arange(n) / 1000.0
    rng = np.random.default_rng(0)
    a = np.full((n, 3), 0.5)
    da, dda = np.zeros_like(a), np.zeros_like(a)
    for j in range(3):
        for f in (0.7, 1.3, 2.1, 2.9):
            w, amp, p = 2 * np.pi * f * (1 + 0.1 * j), 0.02 * rng.uniform(0.5, 1), \
                rng.uniform(0, 2 * np.pi)
            a[:, j] += amp * np.sin(w * t + p)
            da[:, j] += amp * w * np.cos(w * t + p)
            dda[:, j] -= amp * w * w * np.sin(w * t + p)
    tau = noc.inverse_dynamics(chain, a, da, dda)
    return chain, t, np.round(a / 1e-6) * 1e-6, tau + 0.02 * rng.standard_normal(tau.shape)


def rows(quick: bool = False) -> list[dict]:
    """One row per size: median wall time [s] (3 runs at 10^4, 1 at 10^5), peak bytes/sample."""
    out = []
    for n in (10_000,) if quick else (10_000, 100_000):
        chain, t, a, tau = data(n)
        base = noc.base_parameters(chain, friction=True)
        noc.identify(chain, a[:2000], tau[:2000], t=t[:2000], friction=True, base=base)  # warm
        times = []
        for _ in range(3 if n <= 10_000 else 1):
            started = time.perf_counter()
            noc.identify(chain, a, tau, t=t, friction=True, base=base)
            times.append(time.perf_counter() - started)
        tracemalloc.start()
        noc.identify(chain, a, tau, t=t, friction=True, base=base)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        out.append({"name": f"noc.identify, {n:.0e} samples, positions only (GCV spline), "
                            "friction, floating cut", "group": "identification", "per": "run",
                    "median": float(np.median(times)), "q25": float(min(times)),
                    "q75": float(max(times)), "runs": len(times), "n": n,
                    "peak_bytes_per_sample": peak / n, "target_s": TARGETS[n]})
    return out


if __name__ == "__main__":
    for row in rows("--quick" in sys.argv):
        verdict = "ok" if row["median"] <= row["target_s"] else "SLOWER than the target"
        print(f"{row['name']}: {row['median']:.2f} s (target <= {row['target_s']:g} s, "
              f"{verdict}); peak {row['peak_bytes_per_sample']:.0f} bytes per sample")
