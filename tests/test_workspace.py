"""The workspace map: reachability agrees with the kinematics' own limit checks."""

import numpy as np
import pytest

from psp3_pin import Psp3Params, WorkspaceError
from psp3_pin import kinematics as kin
from psp3_pin.workspace import actuator_space_map, margins, task_space_map, workspace_figure

P = Psp3Params()


@pytest.fixture(scope="module")
def ws():
    return task_space_map(P, resolution=9, tilt_max=np.radians(45))


def test_no_nan_and_consistent_fields(ws):
    assert ws.reachable.shape == (9, 9, 9)
    assert not np.isnan(ws.margin).any() and not np.isnan(ws.condition).any()
    assert np.all(ws.margin[ws.reachable] >= 0)
    assert np.all(np.isfinite(ws.condition[ws.reachable]))
    assert np.all(ws.condition[ws.reachable] >= 1.0)
    assert 0.0 < ws.fraction_reachable < 1.0
    assert "reachable" in ws.summary()


def test_reachability_equals_the_limit_check_sample_by_sample(ws):
    z, th, ph = ws.axes
    for i, j, k in np.ndindex(ws.reachable.shape):
        try:
            kin.inverse_kinematics(P, z[i], th[j], ph[k])
            ok = True
        except WorkspaceError:
            ok = False
        assert ok == ws.reachable[i, j, k], (z[i], th[j], ph[k])


def test_home_is_central_and_margins_match_a_hand_computation():
    home = kin.direct_kinematics(P, np.array([0.5, 0.5, 0.5]))
    # a at the middle of [0.2, 0.8] (margin 1), b = 0.18 in [0.05, 0.35]: (0.15-0.02)/0.15
    assert float(margins(P, home)) == pytest.approx((0.15 - 0.02) / 0.15, rel=1e-12)
    ws = task_space_map(P, z=[0.5], theta=[0.0], phi=[0.0])
    assert ws.reachable.item() and ws.margin.item() == pytest.approx((0.15 - 0.02) / 0.15)


def test_actuator_map_agrees_with_direct_kinematics():
    wa = actuator_space_map(P, resolution=5)
    a1, a2, a3 = wa.axes
    for i, j, k in np.ndindex(wa.reachable.shape):
        a = np.array([a1[i], a2[j], a3[k]])
        try:
            kin.direct_kinematics(P, a)
            ok = True
        except WorkspaceError:
            ok = False
        assert ok == wa.reachable[i, j, k], a


def test_figure_draws(ws, tmp_path):
    from psp3_pin import plots

    plots.save(workspace_figure(ws), tmp_path / "ws.png")
    assert (tmp_path / "ws.png").stat().st_size > 1000


def test_workspace_command(tmp_path, capsys):
    import csv

    from psp3_pin.cli import main

    out, png = tmp_path / "ws.csv", tmp_path / "ws.png"
    assert main(["workspace", "--resolution", "5", "--output", str(out), "--plot",
                 str(png)]) == 0
    assert "reachable" in capsys.readouterr().out
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 125
    assert {r["reachable"] for r in rows} == {"0.0", "1.0"}
    assert png.stat().st_size > 1000
    assert main(["workspace", "--resolution", "5", "--output", str(out)]) == 2  # exists
    assert main(["workspace", "--resolution", "1"]) == 2
    assert main(["workspace", "--space", "actuator", "--plot", str(tmp_path / "a.png")]) == 2
    assert main(["workspace", "--space", "actuator", "--resolution", "4"]) == 0
