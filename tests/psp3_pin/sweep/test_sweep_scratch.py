"""A local cluster's scratch files go under the run's output folder and are removed; a campaign
in which every run failed exits 1 with the count (issue 27)."""

import contextlib
import io
import tempfile
from pathlib import Path

import distributed
import pandas as pd
import pytest
from common import ROOT

from psp3_pin.cli import main
from psp3_pin.sweep import connect
from psp3_pin.sweep.report import all_failed


def cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(args))
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture
def system_temp(tmp_path, monkeypatch):
    """A system temp folder of this test's own (other processes use the real one)."""
    folder = tmp_path / "system-temp"
    folder.mkdir()
    monkeypatch.setenv("TMPDIR", str(folder))
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


@pytest.fixture
def scratch_seen(monkeypatch):
    """The ``local_directory`` of each local cluster made, and what it held once started."""
    seen = []
    real = distributed.LocalCluster

    def spy(*args, **kwargs):
        cluster = real(*args, **kwargs)
        folder = Path(kwargs["local_directory"])
        seen.append((folder, sorted(p.name for p in folder.rglob("*"))))
        return cluster

    monkeypatch.setattr(distributed, "LocalCluster", spy)
    return seen


def failing_campaign(tmp_path) -> Path:
    text = (ROOT / "examples" / "campaign.toml").read_text()
    lines = ["initial = 0.5   # every start is outside the workspace" if
             line.startswith("initial =") else line for line in text.splitlines()]
    path = tmp_path / "failing.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_campaign_whose_every_run_failed_exits_1_and_leaves_no_scratch(
        tmp_path, system_temp, scratch_seen):
    out = tmp_path / "camp"
    rc, stdout, err = cli("campaign", "--config", str(failing_campaign(tmp_path)), "--output",
                          str(out), "--workers", "1", "--quiet")
    assert rc == 1
    assert "4 runs: 4 failed" in stdout
    assert err.count("\n") == 1
    assert err.startswith("psp3 campaign: error: all 4 runs failed (4 failed); the first: "
                          "failed: the initial state cannot be completed at t = 0 s")
    # the results are written all the same: they say why
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 4 and not (table["status"] == "ok").any()
    # the cluster's scratch folder was under the output, used (lock files), then removed
    (folder, held), = scratch_seen
    assert folder.parent == out and folder.name.startswith(".dask-scratch-")
    assert any(name.endswith(".lock") or name.endswith(".dirlock") for name in held), held
    assert not folder.exists()
    assert sorted(p.name for p in out.iterdir()) == ["config.json", "histograms.png", "parts",
                                                      "results.parquet"]
    assert list(system_temp.iterdir()) == []
    # resumed: the folder (with no scratch left) holds the run; still all failed
    rc, stdout, err = cli("campaign", "--config", str(failing_campaign(tmp_path)), "--output",
                          str(out), "--workers", "1", "--quiet", "--resume")
    assert rc == 1 and "0 of 2 chunks computed now" in stdout and "all 4 runs failed" in err


def test_without_an_output_folder_the_scratch_is_in_the_system_temp_and_removed(
        system_temp, scratch_seen):
    with connect(workers=1, echo=None) as client:
        assert client.submit(sum, [1, 2]).result() == 3
        (folder, _), = scratch_seen
        assert folder.parent == system_temp and folder.is_dir()
    assert not folder.exists()
    assert list(system_temp.iterdir()) == []


def test_a_failed_start_leaves_no_output_folder(tmp_path, system_temp, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("no cluster")

    monkeypatch.setattr(distributed, "LocalCluster", broken)
    out = tmp_path / "never"
    with pytest.raises(RuntimeError), connect(workers=1, echo=None, scratch=out):
        pass
    assert not out.exists() and list(system_temp.iterdir()) == []


def test_all_failed_is_said_only_when_no_row_is_ok():
    ok = pd.DataFrame({"status": ["ok", "failed: x", "unreachable pose: y"]})
    assert all_failed(ok) is None
    bad = pd.DataFrame({"status": ["unreachable pose: a1 too high", "failed: x",
                                   "unreachable pose: a2"]})
    assert all_failed(bad, "rows") == (
        "all 3 rows failed (2 unreachable pose, 1 failed); the first: unreachable pose: a1 too "
        "high (the status column of results.parquet gives each)")
    assert all_failed(pd.DataFrame({"status": []})) == "no runs: nothing was computed"
