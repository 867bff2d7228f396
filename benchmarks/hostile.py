"""Hostile robot files: what the largest admitted and the smallest refused file cost.

Run from the repository's top folder: ``python benchmarks/hostile.py`` writes
``benchmarks/hostile_results.json`` and prints a table. Each file is loaded in a subprocess of
its own, under a memory limit (``resource.setrlimit(RLIMIT_AS)``) and a timeout, so that a file
that blows up fails its row, not the machine. For each family of files (MJCF hinges, MJCF
nested bodies, URDF chains, closure YAML aliases, a model JSON) it measures, around the limit
of :mod:`noc.loaders`:

- the loader (``noc.loaders.read_mjcf``, ``noc.read_urdf``, ``read_closure_file``, psp3's
  ``read_model``) on the largest admitted file and on the smallest refused one: the time to
  load or to refuse, and the peak memory of the process above what it had after its imports;
- Pinocchio's own parser on the same refused file (where it parses it), to show what the limit
  saves: its time, peak memory and outcome (loaded, ``MemoryError`` under the limit, a crash).

The limits themselves were set from such runs (see ``noc/loaders/__init__.py``). Not part of
the test suite: it asserts nothing.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from noc import loaders  # noqa: E402

MEMORY = 3 << 30  # the address space of each child [bytes]
TIMEOUT = 120.0  # [s]

CHILD = r"""
import json, resource, sys, time
kind, path = sys.argv[1], sys.argv[2]
import pinocchio as pin
import noc
from noc.loaders import read_closure_file, read_mjcf
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
if kind == "model":
    from psp3_pin import Psp3
    from psp3_pin.identification.model_file import read_model
    robot = Psp3()
    chain = robot.chain("spherical")
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
loads = {
    "noc-mjcf": read_mjcf, "noc-urdf": noc.read_urdf, "noc-yaml": read_closure_file,
    "pin-mjcf": pin.buildModelFromMJCF, "pin-urdf": pin.buildModelFromUrdf,
    "model": lambda p: read_model(p, robot.params, "spherical", chain),
}
t = time.perf_counter()
try:
    loads[kind](path)
    outcome = "loaded"
except MemoryError:
    outcome = "MemoryError"
except Exception as exc:
    text = str(exc).replace(path, "FILE")  # the message without the file's name
    outcome = "refused: " + type(exc).__name__ + ": " + text[:300]
elapsed = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"outcome": outcome, "seconds": elapsed, "peak_kB": peak - base}))
"""


def run(kind: str, path: Path) -> dict:
    """Load ``path`` with ``kind`` in a guarded child; its outcome, time and peak memory."""

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    t = time.perf_counter()
    try:
        r = subprocess.run([sys.executable, "-c", CHILD, kind, str(path)], capture_output=True,
                           text=True, timeout=TIMEOUT, preexec_fn=limit, env=env, cwd=ROOT,
                           check=False)
    except subprocess.TimeoutExpired:
        return {"outcome": f"timeout after {TIMEOUT:g} s", "wall_seconds": TIMEOUT}
    wall = time.perf_counter() - t
    if r.returncode != 0 or not r.stdout.strip():
        what = f"crashed (signal {-r.returncode})" if r.returncode < 0 else \
            f"exit {r.returncode}: {r.stderr.strip().splitlines()[-1:]}"
        return {"outcome": what, "wall_seconds": wall}
    result = json.loads(r.stdout.strip().splitlines()[-1])
    return {"outcome": result["outcome"], "seconds": result["seconds"],
            "peak_MB": result["peak_kB"] / 1024, "wall_seconds": wall}


# ------------------------------------------------------------------ the files


def mjcf_hinges(n: int) -> str:
    body = ('<body name="b{k}" pos="0 0 0.1"><joint name="j{k}" type="hinge" axis="0 1 0"/>'
            '<inertial pos="0 0 0" mass="0.1" diaginertia="1e-3 1e-3 1e-3"/>')
    return ("<mujoco><worldbody>" + "".join(body.format(k=k) for k in range(n))
            + "</body>" * n + "</worldbody></mujoco>")


def mjcf_nested(depth: int) -> str:
    body = ('<body name="b{k}" pos="0 0 0.01">'
            '<inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>')
    return ("<mujoco><worldbody>" + "".join(body.format(k=k) for k in range(depth))
            + "</body>" * depth + "</worldbody></mujoco>")


def urdf_chain(n: int) -> str:
    link = ('<link name="l{}"><inertial><mass value="0.1"/><inertia ixx="1e-3" ixy="0" '
            'ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>')
    joint = ('<joint name="j{0}" type="revolute"><parent link="l{1}"/><child link="l{0}"/>'
             '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>'
             '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    return ('<robot name="chain">' + link.format(0)
            + "".join(link.format(k) + joint.format(k, k - 1) for k in range(1, n + 1))
            + "</robot>")


def yaml_aliases(levels: int, fanout: int = 9) -> str:
    lines = [f'a0: &a0 [{", ".join(["lol"] * fanout)}]']
    lines += [f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * fanout)}]"
              for k in range(1, levels + 1)]
    return "\n".join(lines) + f"\nclosed_loop: *a{levels}\n"


def model_json(depth: int) -> str:
    return "[" * depth + "]" * depth


def cases() -> list[dict]:
    """Each family: its limit, its largest admitted and smallest refused file."""
    nv, depth, joints = loaders.MAX_CHAIN_NV, loaders.MAX_DEPTH, loaders.MAX_JOINTS
    return [
        {"family": "MJCF nested hinge bodies", "limit": f"MAX_CHAIN_NV = {nv}",
         "loader": "noc-mjcf", "pinocchio": "pin-mjcf", "ext": ".xml", "make": mjcf_hinges,
         "admitted": nv, "refused": [nv + 1, 999]},
        {"family": "MJCF nested bodies without joints", "limit": f"MAX_DEPTH = {depth}",
         "loader": "noc-mjcf", "pinocchio": "pin-mjcf", "ext": ".xml", "make": mjcf_nested,
         "admitted": depth - 3, "refused": [depth - 2, 20_000]},
        {"family": "URDF serial chain", "limit": f"MAX_JOINTS = {joints}, MAX_BODIES = "
         f"{loaders.MAX_BODIES}", "loader": "noc-urdf", "pinocchio": "pin-urdf",
         "ext": ".urdf", "make": urdf_chain, "admitted": joints, "refused": [joints + 1]},
        {"family": "closure YAML, nested aliases of fan-out 9 (levels; admitted by the "
         "YAML limits, then refused as not frame pairs)",
         "limit": f"MAX_YAML_NODES = {loaders.MAX_YAML_NODES}", "loader": "noc-yaml",
         "pinocchio": None, "ext": ".yaml", "make": yaml_aliases, "admitted": 2,
         "refused": [3, 9]},
        {"family": "model JSON nested (depth)", "limit": "the JSON parser's recursion limit",
         "loader": "model", "pinocchio": None, "ext": ".json", "make": model_json,
         "admitted": None, "refused": [100_000]},
    ]


def main() -> int:
    rows = []
    folder = Path(tempfile.mkdtemp(prefix="noc-hostile-bench-"))
    t0 = time.perf_counter()
    for case in cases():
        sizes = ([("admitted", case["admitted"])] if case["admitted"] is not None else []) + \
            [("refused", n) for n in case["refused"]]
        for role, n in sizes:
            path = folder / f"f{n}{case['ext']}"
            path.write_text(case["make"](n), encoding="utf-8")
            row = {"family": case["family"], "limit": case["limit"], "size": n,
                   "role": role, "bytes": path.stat().st_size,
                   "noc": run(case["loader"], path)}
            if role == "refused" and case["pinocchio"]:
                row["pinocchio_alone"] = run(case["pinocchio"], path)
            rows.append(row)
            noc_row, pin_row = row["noc"], row.get("pinocchio_alone", {})
            print(f"{case['family'][:38]:38s} {role:8s} {n:7d} {row['bytes']:9d} B  noc: "
                  f"{noc_row.get('seconds', float('nan')):7.3f} s "
                  f"{noc_row.get('peak_MB', float('nan')):7.1f} MB "
                  f"{noc_row['outcome'][:90]}"
                  + (f" | Pinocchio alone: {pin_row.get('seconds', float('nan')):.2f} s "
                     f"{pin_row.get('peak_MB', float('nan')):.0f} MB {pin_row['outcome'][:40]}"
                     if pin_row else ""), flush=True)
    out = {"machine": {"python": platform.python_version(), "platform": platform.platform(),
                       "cpus": os.cpu_count(), "load_average": os.getloadavg()},
           "memory_limit_bytes": MEMORY, "timeout_s": TIMEOUT, "rows": rows,
           "run_time_s": time.perf_counter() - t0, "date": time.strftime("%Y-%m-%d")}
    (ROOT / "benchmarks" / "hostile_results.json").write_text(json.dumps(out, indent=1) + "\n")
    shutil.rmtree(folder, ignore_errors=True)
    print(f"wrote benchmarks/hostile_results.json ({out['run_time_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
