"""The Dask engine on one 2-worker local cluster: loopback only, chunks as tasks with plain
payloads, parts streamed to disk, resume after an interruption, the folder rules, the scheduler
errors, and the commands on it (the example files included)."""

import contextlib
import io
import os
import pickle
import socket
import time
import tomllib
import urllib.request

import pandas as pd
import pytest
from common import ROOT
from processes import listening
from sweep_expected import check_row

from psp3_pin import Psp3Params
from psp3_pin.cli import main
from psp3_pin.errors import UsageError
from psp3_pin.sweep import connect, run
from psp3_pin.sweep.campaign import CampaignTask, draw_runs
from psp3_pin.sweep.campaign_config import load_campaign
from psp3_pin.sweep.config import parse_sweep
from psp3_pin.sweep.runner import sweep_task
from psp3_pin.trajectories import named

SMALL = """
[sweep]
trajectories = ["seed", "aggressive"]
samples = 21
chunk_size = 2
coverage_resolution = 3
[grid]
rail_radii = [0.17, 0.18]
slider_mass = {min = 0.4, max = 0.6, n = 3}
a_limits = [[0.2, 0.8], [0.1, 0.3]]     # the second is invalid with home_a 0.5
[screw]
lead = 0.005
efficiency = 0.9
"""


@pytest.fixture(scope="module")
def cluster():
    lines = []
    with connect(workers=2, echo=lines.append) as client:
        yield client, lines


def config(text=SMALL):
    return parse_sweep(tomllib.loads(text), "small.toml")


def cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(args))
    return rc, out.getvalue(), err.getvalue()


def test_the_local_cluster_listens_on_loopback_only(cluster):
    client, lines = cluster
    workers = set(client.run(os.getpid).values())
    assert len(workers) == 2 and os.getpid() not in workers
    found = [addr for pid in workers for addr in listening(pid)]
    assert len(found) >= 2  # each worker listens somewhere
    assert {addr for addr, _ in found} == {"127.0.0.1"}
    # the scheduler, the dashboard and the nannies run in this process: loopback only
    info = client.scheduler_info()["workers"]
    ports = {int(w["nanny"].rsplit(":", 1)[1]) for w in info.values()}
    ports.add(int(client.scheduler.address.rsplit(":", 1)[1]))
    link = client.dashboard_link
    ports.add(int(link.split(":")[2].split("/")[0]))
    assert len(ports) == 4
    mine = {(a, p) for a, p in listening(os.getpid()) if p in ports}
    assert mine == {("127.0.0.1", p) for p in ports}
    assert lines == [f"dask dashboard: {link}"] and link.startswith("http://127.0.0.1:")
    with urllib.request.urlopen(link, timeout=10) as page:  # the dashboard serves
        assert page.status == 200


def test_task_payloads_hold_no_pinocchio_object():
    task = sweep_task(config())
    payload = pickle.dumps((task, 0, 2))
    assert b"pinocchio" not in payload and b"ClosedChain" not in payload
    camp = load_campaign(ROOT / "examples" / "campaign.toml")
    payload = pickle.dumps((CampaignTask(camp, draw_runs(camp)), 0, 2))
    assert b"pinocchio" not in payload and b"ClosedChain" not in payload
    # a planted fault: a model in the payload would show
    robot_payload = pickle.dumps(__import__("psp3_pin").Psp3().model())
    assert b"pinocchio" in robot_payload


def test_sweep_rows_resume_and_folder_rules(cluster, tmp_path):
    client, _ = cluster
    out = tmp_path / "run"
    table = run(config(), client, output=out)
    assert len(table) == 2 * 3 * 2 * 2 and table.attrs["computed_chunks"] == [0, 1, 2, 3, 4, 5]
    assert sorted(p.name for p in (out / "parts").iterdir()) == [
        f"part-{i:06d}.parquet" for i in range(6)]
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), table)
    # failed designs are rows; the others are computed
    bad = table[table["a_limits_2"] == 0.3]
    assert len(bad) == 12 and bad["status"].str.startswith("invalid parameters").all()
    assert bad["peak_force_1"].isna().all()
    good = table[table["a_limits_2"] == 0.8]
    assert (good["status"] == "ok").all()
    # a few rows against an independent evaluation, to 1e-12
    for _, row in good.iloc[[0, 3, 10]].iterrows():
        params = Psp3Params(rail_radii=(row["rail_radii_1"],) * 3,
                            slider_mass=row["slider_mass"])
        check_row(row, params, named(row["trajectory"], params).sample(21), 0.005, 0.9)
    # the same table in memory
    pd.testing.assert_frame_equal(run(config(), client), table, check_like=False)

    # a killed run keeps its parts; --resume computes only what is missing
    for k in (1, 4):
        (out / "parts" / f"part-{k:06d}.parquet").unlink()
    (out / "results.parquet").unlink()
    again = run(config(), client, output=out, resume=True)
    assert again.attrs["computed_chunks"] == [1, 4]
    pd.testing.assert_frame_equal(again, table)

    with pytest.raises(UsageError, match="exists; use --resume to finish its run, --force"):
        run(config(), client, output=out)
    changed = config(SMALL.replace("n = 3", "n = 2"))
    with pytest.raises(UsageError, match="holds a run of another configuration"):
        run(changed, client, output=out, resume=True)
    keep = out / "notes.txt"
    keep.write_text("mine")
    fresh = run(changed, client, output=out, force=True)
    assert len(fresh) == 2 * 2 * 2 * 2 and keep.read_text() == "mine"  # only our files go
    assert len(list((out / "parts").iterdir())) == 4


def test_an_interrupted_run_keeps_its_finished_chunks(cluster, tmp_path):
    client, _ = cluster
    out = tmp_path / "run"
    full = run(config(), client)
    calls = []

    def stop_after_first(n):
        calls.append(n)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(config(), client, output=out, progress=stop_after_first)
    kept = sorted(int(p.stem[5:]) for p in (out / "parts").iterdir())
    assert len(kept) == 1 and not (out / "results.parquet").exists()
    done = run(config(), client, output=out, resume=True)
    assert sorted(done.attrs["computed_chunks"]) == sorted(set(range(6)) - set(kept))
    pd.testing.assert_frame_equal(done, full)


def closed_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_an_unreachable_scheduler_is_one_line_before_any_work(tmp_path):
    out = tmp_path / "never"
    start = time.monotonic()
    rc, stdout, err = cli("sweep", "--config", str(ROOT / "examples" / "sweep.toml"),
                          "--output", str(out), "--scheduler",
                          f"tcp://127.0.0.1:{closed_port()}", "--timeout", "1")
    assert rc == 2 and time.monotonic() - start < 15
    assert err.count("\n") == 1 and "cannot reach the scheduler at tcp://127.0.0.1:" in err
    assert "start it (dask scheduler) or check the address" in err
    assert not out.exists() and stdout == ""
    rc, _, err = cli("campaign", "--config", str(ROOT / "examples" / "campaign.toml"),
                     "--output", str(out), "--scheduler", "localhost")
    assert rc == 2 and "expected an address such as tcp://HOST:8786" in err


def test_bad_config_and_folder_errors_on_the_command_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid]\nslider_mas = [0.5]\n")
    rc, _, err = cli("sweep", "-c", str(bad), "-o", str(tmp_path / "x"))
    assert rc == 2 and err.count("\n") == 1 and "unknown parameter 'slider_mas'" in err
    assert not (tmp_path / "x").exists()
    afile = tmp_path / "afile"
    afile.write_text("keep")
    rc, _, err = cli("sweep", "-c", str(ROOT / "examples" / "sweep.toml"), "-o", str(afile))
    assert rc == 2 and "is not a folder" in err and afile.read_text() == "keep"
    rc, _, err = cli("sweep", "-c", str(ROOT / "examples" / "sweep.toml"), "-o",
                     str(tmp_path / "x"), "--resume", "--force")
    assert rc == 2 and "not allowed with argument" in err


def test_the_sweep_example_on_the_scheduler(cluster, tmp_path):
    # (the command on its own local cluster: test_sweep_kill.py)
    client, _ = cluster
    out = tmp_path / "sweep-out"
    rc, stdout, err = cli("sweep", "--config", str(ROOT / "examples" / "sweep.toml"),
                          "--output", str(out), "--csv", "--quiet", "--scheduler",
                          client.scheduler.address)
    assert rc == 0, err
    assert f"dask dashboard: {client.dashboard_link}" in stdout
    assert "3 of 3 chunks computed now" in stdout and "best designs" in stdout
    assert "12 designs x 2 trajectories = 24 rows: 24 ok" in stdout
    for name in ("results.parquet", "results.csv", "pareto.png", "config.json"):
        assert (out / name).stat().st_size > 0
    table = pd.read_parquet(out / "results.parquet")
    csv = pd.read_csv(out / "results.csv")
    assert (csv["peak_force_1"].to_numpy() == table["peak_force_1"].to_numpy()).all()


def test_the_campaign_example_on_the_scheduler(cluster, tmp_path):
    client, _ = cluster
    out = tmp_path / "camp"
    args = ("campaign", "--config", str(ROOT / "examples" / "campaign.toml"), "--output",
            str(out), "--scheduler", client.scheduler.address, "--quiet")
    rc, stdout, err = cli(*args)
    assert rc == 0, err
    assert "2 of 2 chunks computed now" in stdout and "4 runs: 4 ok" in stdout
    table = pd.read_parquet(out / "results.parquet")
    assert (table["status"] == "ok").all() and len(table) == 4
    assert (table["energy_residual"] < 1e-5).all()
    assert (table["peak_tracking_error"] > 0).all()
    assert (out / "histograms.png").stat().st_size > 0
    rc, _, err = cli(*args)
    assert rc == 2 and "exists; use --resume" in err
    rc, stdout, _ = cli(*args, "--resume")
    assert rc == 0 and "0 of 2 chunks computed now, 2 were on disk" in stdout
