"""Benchmark of design sweeps on Dask: designs per second, the cost of a chunk, the chunk size.

Run from the repository's top folder: ``python benchmarks/sweep.py`` (``--quick`` for fewer
designs). It measures, for one design on the seed trajectory (201 samples, a ball screw, a
5 x 5 x 5 coverage grid), in two sweeps: masses only (designs of one geometry share the
kinematics within a chunk) and the geometry (every design its own kinematics):

- the cost of one design in one process, without Dask (``evaluate_chunk`` on a range);
- on a local cluster of 1 worker, the wall time of sweeps cut into chunks of several sizes S,
  fitted as ``T = (M / S) o + M c``: the fixed cost o of a chunk (submission, scheduling, the
  parquet part written by the client) and the cost c of a design;
- from them the chunk size that keeps the overhead o / (S c) below 5 %;
- designs per second on 1 and 2 workers with that chunk size (8 chunks);
- the paper estimate of 10^6 designs on N workers: 10^6 (c + o / S) / N.

Writes ``benchmarks/sweep_results.json``. Not part of the test suite: it asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from psp3_pin.sweep import connect, run  # noqa: E402
from psp3_pin.sweep.config import parse_sweep  # noqa: E402
from psp3_pin.sweep.runner import evaluate_chunk, sweep_task  # noqa: E402

#: Two sweeps: masses only (one geometry: designs share the kinematics, the trajectory and
#: the coverage within a chunk), and the geometry (every design its own kinematics).
TEMPLATE = """
[sweep]
trajectories = ["seed"]
samples = 201
chunk_size = {chunk}
coverage_resolution = 5
[grid]
{grid}
[screw]
lead = 0.005
"""
GRIDS = {
    "masses": ("slider_mass = {{min = 0.3, max = 0.7, n = {n}}}\n"
               "platform_mass = {{min = 0.8, max = 1.5, n = {n}}}"),
    "geometry": ("rail_radii = {{min = 0.16, max = 0.2, n = {n}}}\n"
                 "slider_mass = {{min = 0.3, max = 0.7, n = {n}}}"),
}


def config(kind: str, designs: int, chunk: int):
    text = TEMPLATE.format(chunk=chunk, grid=GRIDS[kind].format(n=designs))
    return parse_sweep(tomllib.loads(text), "bench")


def timed_sweep(client, kind: str, designs: int, chunk: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run(config(kind, designs, chunk), client, output=Path(tmp) / "out")
        return time.perf_counter() - start


def scenario(kind: str, quick: bool) -> dict[str, object]:
    """Serial cost, chunk overhead, chunk size, designs per second on 1 and 2 workers."""
    m = 64 if quick else 256
    task = sweep_task(config(kind, m, m))
    evaluate_chunk(task, 0, 4)  # compile / load the kernels
    start = time.perf_counter()
    evaluate_chunk(task, 0, m)
    serial = (time.perf_counter() - start) / m
    print(f"[{kind}] one design in one process: {serial * 1e3:.3f} ms")
    sizes = [1, 4, 16, 64, 256]
    counts = {s: min(m * s // 16 if s < 16 else m * 4, 4096) for s in sizes}
    with connect(workers=1, echo=None) as client:
        timed_sweep(client, kind, 32, 8)  # warm the worker (kernels, imports)
        walls = {s: min(timed_sweep(client, kind, counts[s], s) for _ in range(2))
                 for s in sizes}
        # T = (M / S) o + M c: least squares over the sizes
        a = np.array([[counts[s] / s, counts[s]] for s in sizes])
        b = np.array([walls[s] for s in sizes])
        (overhead, per_design), *_ = np.linalg.lstsq(a, b, rcond=None)
        for s in sizes:
            print(f"[{kind}] 1 worker, {counts[s]:5d} designs in chunks of {s:3d}: "
                  f"{counts[s] / walls[s]:8.1f} designs/s")
        chunk = max(1, math.ceil(20.0 * overhead / per_design))
        chunk = 1 << math.ceil(math.log2(chunk))  # a power of two at least that
        print(f"[{kind}] fixed cost of a chunk o = {overhead * 1e3:.2f} ms, of a design c = "
              f"{per_design * 1e3:.3f} ms on a worker: chunks of {chunk} or more keep the "
              f"overhead o / (S c) below 5 % ({100 * overhead / (chunk * per_design):.1f} %)")
        total = 8 * chunk  # 8 chunks: both workers busy, a ragged end of at most one chunk
        rate1 = total / min(timed_sweep(client, kind, total, chunk) for _ in range(2))
    with connect(workers=2, echo=None) as client:
        timed_sweep(client, kind, 32, 8)
        rate2 = total / min(timed_sweep(client, kind, total, chunk) for _ in range(2))
    print(f"[{kind}] {total} designs in chunks of {chunk}: {rate1:.1f} designs/s on 1 "
          f"worker, {rate2:.1f} on 2 workers ({rate2 / rate1:.2f}x)")
    per = per_design + overhead / chunk
    estimate = {n: 1e6 * per / n for n in (1, 2, 8, 32, 128)}
    for n, secs in estimate.items():
        print(f"[{kind}] 10^6 designs on {n:3d} workers: {secs / 60:8.1f} min")
    return {"design_cost_serial_s": serial,
            "sizes": {str(s): {"designs": counts[s], "wall_s": walls[s]} for s in sizes},
            "chunk_overhead_s": overhead, "design_cost_worker_s": per_design,
            "chunk_size_5pc": chunk, "designs_rate": total,
            "designs_per_s_1_worker": rate1, "designs_per_s_2_workers": rate2,
            "estimate_1e6_designs_s": {str(n): v for n, v in estimate.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer designs")
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "sweep_results.json"))
    args = parser.parse_args()
    report: dict[str, object] = {
        "machine": platform.processor() or platform.machine(), "cores": os.cpu_count(),
        "python": platform.python_version(), "load_average_before": os.getloadavg()[0]}
    started = time.perf_counter()
    for kind in GRIDS:
        report[kind] = scenario(kind, args.quick)
    report["wall_s"] = time.perf_counter() - started
    report["load_average_after"] = os.getloadavg()[0]
    Path(args.output).write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {args.output} ({report['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
