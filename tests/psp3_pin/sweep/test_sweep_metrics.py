"""One design on one trajectory: every metric against an independent evaluation (1e-12), the
failure statuses, and the Pareto front against brute force."""

import math

import numpy as np
import pytest
from common import NONSYM
from sweep_expected import check_row, expected_coverage

from psp3_pin import Psp3Params
from psp3_pin.actuators import BallScrew
from psp3_pin.errors import InvalidParameter, SingularConfiguration, WorkspaceError
from psp3_pin.sweep.metrics import METRICS, MetricOptions, design_rows, status_of
from psp3_pin.sweep.report import pareto_front, summary
from psp3_pin.trajectories import named


@pytest.mark.parametrize("params", [Psp3Params(slider_mass=0.62), NONSYM],
                         ids=["seed-robot", "nonsymmetric"])
def test_rows_equal_an_independent_evaluation(params):
    changes = {n: getattr(params, n) for n in Psp3Params.field_names()}
    opts = MetricOptions(samples=41, screw=BallScrew(lead=0.004, efficiency=0.85),
                         coverage_resolution=4, coverage_tilt=math.radians(25))
    rows = design_rows(changes, ("seed", "aggressive"), opts)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for name, row in zip(("seed", "aggressive"), rows, strict=True):
        check_row(row, params, named(name, params).sample(41), 0.004, 0.85)
        assert row["workspace_coverage"] == expected_coverage(params, 4, math.radians(25))
    assert rows[1]["peak_force_1"] > rows[0]["peak_force_1"] + 1.0  # the motions differ


def test_a_sampled_trajectory_is_used_as_given_and_no_screw_gives_nan():
    traj = named("seed").sample(33)
    (row,) = design_rows({}, (traj,), MetricOptions(coverage_resolution=0))
    check_row(row, Psp3Params(), traj)
    assert math.isnan(row["peak_motor_torque"]) and math.isnan(row["workspace_coverage"])


def test_failed_designs_are_rows_with_the_reason():
    opts = MetricOptions(samples=21, coverage_resolution=2)
    # invalid only together: home_a outside a_limits
    (bad,) = design_rows({"a_limits": (0.1, 0.3)}, ("seed",), opts)
    assert bad["status"].startswith("invalid parameters: invalid parameter home_a")
    # rails too far apart for the aggressive motion: b leaves its limits
    far = design_rows({"rail_radii": (0.18, 0.18, 0.5)}, ("seed", "aggressive"), opts)
    for row in far:
        assert row["status"].startswith("unreachable pose: outside the workspace")
        assert all(math.isnan(row[k]) for k in METRICS)
    assert status_of(SingularConfiguration(np.zeros(3), math.inf, 1e8)).startswith(
        "singular: singular configuration")
    assert status_of(WorkspaceError("b1 too long", 3)).startswith("unreachable pose:")
    assert status_of(InvalidParameter("x", 1, "bad")) == "invalid parameters: invalid " \
        "parameter x = 1: bad"
    long = status_of(WorkspaceError("x" * 1000))
    assert len(long) == 240 and long.endswith("[...]")


def test_pareto_front_equals_brute_force():
    rng = np.random.default_rng(5)
    force = rng.integers(0, 8, 200).astype(float)
    cover = rng.integers(0, 8, 200) / 8.0
    mask = pareto_front(force, cover)
    for i in range(200):
        dominated = np.any((force <= force[i]) & (cover >= cover[i])
                           & ((force < force[i]) | (cover > cover[i])))
        assert mask[i] == (not dominated), i
    # a planted fault: a point that beats every other one is the whole front
    force[7], cover[7] = -1.0, 2.0
    assert np.flatnonzero(pareto_front(force, cover)).tolist() == [7]


def test_summary_lists_the_front():
    import pandas as pd

    rows = []
    for d, (f, c) in enumerate([(10.0, 0.5), (12.0, 0.7), (11.0, 0.4), (9.0, 0.2)]):
        rows.append({"design": d, "trajectory": "seed", "slider_mass": 0.1 * d,
                     **dict.fromkeys(METRICS, 1.0), "peak_force_2": f,
                     "workspace_coverage": c, "status": "ok"})
    rows.append({"design": 4, "trajectory": "seed", "slider_mass": 0.4,
                 **dict.fromkeys(METRICS, math.nan), "status": "singular: x"})
    text = summary(pd.DataFrame(rows))
    assert "5 designs x 1 trajectories = 5 rows: 4 ok, 1 singular" in text
    lines = text.splitlines()
    shown = [int(line.split()[0]) for line in lines[3:]]
    assert shown == [3, 0, 1]  # design 2 is dominated by design 0


def test_designs_of_one_geometry_share_the_kinematics_with_the_same_numbers():
    opts = MetricOptions(samples=21, screw=BallScrew(lead=0.005), coverage_resolution=3)
    designs = [{"slider_mass": m, "rail_radii": (r,) * 3}
               for r in (0.17, 0.18) for m in (0.4, 0.5, 0.6)]
    cache = {}
    shared = [design_rows(d, ("seed", "aggressive"), opts, cache) for d in designs]
    alone = [design_rows(d, ("seed", "aggressive"), opts) for d in designs]
    assert shared == alone
    # per geometry: one coverage, and per trajectory one sampling and one kinematics
    assert len(cache) == 2 * (1 + 2 + 2)
    assert shared[0][0]["peak_force_1"] != shared[1][0]["peak_force_1"]  # the masses count


def test_a_csv_trajectory_is_read_on_the_client_and_named_after_its_file(tmp_path):
    from psp3_pin.sweep.config import parse_sweep
    from psp3_pin.sweep.runner import evaluate_chunk, sweep_task
    from psp3_pin.trajectories import from_csv

    traj = named("aggressive").sample(31)
    path = tmp_path / "motion.csv"
    cols = traj.as_columns()
    names = ["t", "a1", "a2", "a3", "da1", "da2", "da3", "dda1", "dda2", "dda3"]
    lines = [",".join(names)] + [",".join(repr(float(cols[n][k])) for n in names)
                                 for k in range(31)]
    path.write_text("\n".join(lines) + "\n")
    import tomllib

    cfg = parse_sweep(tomllib.loads("[sweep]\ntrajectories = ['motion.csv', 'seed']\n"
                                    "coverage_resolution = 0\n[grid]\nslider_mass = [0.45]"),
                      "t.toml", tmp_path)
    task = sweep_task(cfg)
    assert task.labels == ("motion.csv", "seed")
    frame = evaluate_chunk(task, 0, 1)
    assert frame["trajectory"].tolist() == ["motion.csv", "seed"]
    assert (frame["status"] == "ok").all()
    params = Psp3Params(slider_mass=0.45)
    check_row(frame.iloc[0], params, from_csv(path))
    check_row(frame.iloc[1], params, named("seed", params).sample(201))
