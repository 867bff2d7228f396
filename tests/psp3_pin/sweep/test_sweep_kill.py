"""A sweep killed (SIGKILL, in a subprocess) keeps its finished chunks, and ``psp3 sweep
--resume`` on a local cluster (the one cluster of this module) computes only the missing ones."""

import contextlib
import io
import os
import signal
import subprocess
import sys
import time

import pandas as pd
from common import ROOT

from psp3_pin.cli import main
from psp3_pin.sweep.config import load_sweep
from psp3_pin.sweep.runner import evaluate_chunk, sweep_task

CONFIG = """
[sweep]
trajectories = ["aggressive"]
samples = 8001           # slow designs, so that the kill lands midway
chunk_size = 1
workers = 2
coverage_resolution = 3
[grid]
rail_radii = {min = 0.17, max = 0.19, n = 30}
"""


def test_a_killed_sweep_resumes_with_only_the_missing_chunks(tmp_path):
    cfg = tmp_path / "slow.toml"
    cfg.write_text(CONFIG)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "psp3_pin", "sweep", "-c", str(cfg), "-o",
                             str(out), "--quiet"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True, env=env)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "parts").is_dir() and len(list((out / "parts").glob("part-*"))) >= 3:
                break
            time.sleep(0.01)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the command and its cluster, at once
        proc.wait(timeout=30)
    kept = sorted((out / "parts").glob("part-*.parquet"))
    assert 3 <= len(kept) < 30, len(kept)
    before = {p.name: pd.read_parquet(p) for p in kept}  # finished parts are whole
    assert not (out / "results.parquet").exists()

    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(io.StringIO()):
        rc = main(["sweep", "-c", str(cfg), "-o", str(out), "--resume", "--quiet"])
    text = stdout.getvalue()
    assert rc == 0
    assert "dask dashboard: http://127.0.0.1:" in text  # the local cluster's
    assert f"{30 - len(kept)} of 30 chunks computed now, {len(kept)} were on disk" in text
    table = pd.read_parquet(out / "results.parquet")
    assert table["design"].tolist() == list(range(30)) and (table["status"] == "ok").all()
    for name, part in before.items():  # kept as they were
        pd.testing.assert_frame_equal(pd.read_parquet(out / "parts" / name), part)
    # the resumed table is the table of one uninterrupted evaluation
    task = sweep_task(load_sweep(cfg))
    first_kept = int(kept[0].stem[5:])
    missing = min(set(range(30)) - {int(p.stem[5:]) for p in kept})
    for k in (first_kept, missing):
        pd.testing.assert_frame_equal(table.iloc[[k]].reset_index(drop=True),
                                      evaluate_chunk(task, k, k + 1))
    assert not list((out / "parts").glob(".part-*"))  # no temporary file left
