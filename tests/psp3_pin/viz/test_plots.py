"""The figures: legends never cover data, every axis names its quantity and unit, no floating
offset text, titles name the motion, and the plotted data is what the docstrings say."""

import re

import numpy as np
import pytest

from psp3_pin import InvalidParameter, Psp3Error
from psp3_pin.trajectories import aggressive, seed
from psp3_pin.viz import plots
from psp3_pin.viz.simulation import simulation_figure
from psp3_pin.viz.workspace import workspace_figure
from psp3_pin.workspace import task_space_map

UNIT = re.compile(r"\[[^\]]+\]$")


@pytest.fixture(scope="module")
def aggressive_run(robot):
    import noc

    traj = aggressive(robot.params).sample(801)
    tau = noc.inverse_dynamics(robot.chain("spherical"), traj.a, traj.da, traj.dda)
    pose = robot.direct_kinematics(traj.a)
    return traj, tau, pose.parasitic


def _simulation_like(n=801, residual_scale=1e-11):
    """Arrays shaped like the aggressive computed-torque run of the README (0.5 J swings from
    the first samples on, a 1e-11 J balance residual)."""
    t = np.linspace(0.0, 2.0, n)
    rng = np.random.default_rng(3)
    error = 5e-3 * np.exp(-12.0 * t)[:, None] * np.array([1.0, 1e-9, 1e-9]) + 1e-13
    energy = 3.0 + 0.5 * np.sin(2.0 * np.pi * 2.5 * t) - 0.5 * (1 - np.cos(2 * np.pi * 2.5 * t))
    work = energy - energy[0] + residual_scale * rng.standard_normal(n).cumsum() / 10
    return t, error, energy, work


def _drawn(fig):
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _legends(fig):
    found = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return found + list(fig.legends)


def _covered_points(fig):
    """Data points (of every line, densified in display space) inside a legend's box."""
    renderer = _drawn(fig)
    hits = []
    for legend in _legends(fig):
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            frame = ax.get_window_extent(renderer)
            for line in ax.get_lines():
                xy = line.get_transform().transform(line.get_xydata())
                xy = xy[np.all(np.isfinite(xy), axis=1)]
                s = np.linspace(0, len(xy) - 1, 10 * len(xy))
                xy = np.stack([np.interp(s, np.arange(len(xy)), xy[:, k]) for k in (0, 1)], 1)
                inside = ((xy[:, 0] >= frame.x0) & (xy[:, 0] <= frame.x1)
                          & (xy[:, 1] >= frame.y0) & (xy[:, 1] <= frame.y1))
                xy = xy[inside]
                cover = ((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1)
                         & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1))
                if np.any(cover):
                    hits.append((legend.get_texts()[0].get_text(), line.get_label(),
                                 int(cover.sum())))
    return hits


def _check_axes(fig):
    """Every labelled axis has a unit; no offset or multiplier text anywhere."""
    _drawn(fig)
    for ax in fig.axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert not label or UNIT.search(label), label
        for axis in (ax.xaxis, ax.yaxis):
            assert axis.get_offset_text().get_text() == "", (ax.get_ylabel(), axis)


def _figures(aggressive_run):
    traj, tau, parasitic = aggressive_run
    t, error, energy, work = _simulation_like()
    return {
        "forces": plots.forces_figure(traj.t, tau, traj.a, torque=tau * 1.77e-3),
        "parasitic": plots.parasitic_figure(traj.t, parasitic, trajectory=traj.name),
        "simulation": simulation_figure(t, error, energy, work),
        "simulation with friction": simulation_figure(t, error, energy, work + 0.1 * t,
                                                      dissipated=0.1 * t),
        "workspace": workspace_figure(task_space_map(resolution=13)),
    }


def test_legends_never_cover_data(aggressive_run):
    import matplotlib.pyplot as plt

    for name, fig in _figures(aggressive_run).items():
        try:
            assert _covered_points(fig) == [], name
            fbox = fig.bbox
            for legend in _legends(fig):  # and each legend is on the figure
                box = legend.get_window_extent()
                assert fbox.x0 <= box.x0 and box.x1 <= fbox.x1 + 1, name
                assert fbox.y0 <= box.y0 and box.y1 <= fbox.y1 + 1, name
        finally:
            plt.close(fig)


def test_axis_labels_have_units_and_no_offset_text(aggressive_run):
    import matplotlib.pyplot as plt

    for fig in _figures(aggressive_run).values():
        try:
            _check_axes(fig)
        finally:
            plt.close(fig)


def test_the_seed_motion_has_no_offset_either(robot):
    # a ~ 500 mm +- 17 mm: matplotlib would otherwise pick an offset for such axes
    traj = seed(robot.params).sample(201)
    import matplotlib.pyplot as plt

    fig = plots.forces_figure(traj.t, np.full((201, 3), 8.175) + 1e-4 * traj.a, traj.a)
    try:
        _check_axes(fig)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("scale, prefix", [(1e-11, "pJ"), (3e-4, "mJ"), (2.0, "J"),
                                           (2e-14, "fJ"), (0.0, "J")])
def test_the_balance_residual_is_drawn_in_named_scaled_units(scale, prefix):
    import matplotlib.pyplot as plt

    t, error, energy, work = _simulation_like(residual_scale=scale)
    fig = simulation_figure(t, error, energy, work)
    try:
        twin = [ax for ax in fig.axes if ax.get_ylabel().startswith("balance residual")]
        assert len(twin) == 1
        assert twin[0].get_ylabel().endswith(f"[{prefix}]")
        factor = {"pJ": 1e-12, "mJ": 1e-3, "J": 1.0, "fJ": 1e-15}[prefix]
        (line,) = twin[0].get_lines()
        expected = work - (energy - energy[0])  # work is counted from t[0]
        np.testing.assert_allclose(line.get_ydata() * factor, expected, rtol=1e-12,
                                   atol=1e-30)
        if scale:
            assert 1.0 <= np.abs(line.get_ydata()).max() < 1000.0
        _check_axes(fig)
    finally:
        plt.close(fig)


def test_parasitic_title_names_the_trajectory(aggressive_run):
    import matplotlib.pyplot as plt

    traj, _, parasitic = aggressive_run
    for kwargs, want in (({"trajectory": "aggressive"}, "Parasitic motion of the platform: "
                          "aggressive"),
                         ({"trajectory": "my.csv", "title": "Custom"}, "Custom"),
                         ({}, "Parasitic motion of the platform")):  # the old call
        fig = plots.parasitic_figure(traj.t, parasitic, **kwargs)
        assert fig.get_suptitle() == want
        plt.close(fig)


def test_forces_figure_draws_what_its_docstring_says(aggressive_run):
    import matplotlib.pyplot as plt

    traj, tau, _ = aggressive_run
    torque = tau * 1.77e-3
    fig = plots.forces_figure(traj.t, tau, traj.a, torque=torque, title="T")
    try:
        forces, positions, torques = fig.axes
        assert forces.get_ylabel() == "slider force [N]"
        assert positions.get_ylabel() == "actuated position [mm]"
        assert torques.get_ylabel() == "motor torque [mN m]"
        for i in range(3):  # absolute positions in mm, torques in mN m
            np.testing.assert_array_equal(forces.get_lines()[i].get_ydata(), tau[:, i])
            np.testing.assert_array_equal(positions.get_lines()[i].get_ydata(),
                                          traj.a[:, i] * 1e3)
            np.testing.assert_array_equal(torques.get_lines()[i].get_ydata(),
                                          torque[:, i] * 1e3)
        assert fig.get_suptitle() == "T"
        doc = plots.forces_figure.__doc__
        assert "relative" not in doc and "drawn in mm" in doc and "mN m" in doc
    finally:
        plt.close(fig)
    fig = plots.forces_figure(traj.t, tau, traj.a)  # without torque: two panels
    assert len(fig.axes) == 2 and fig.get_suptitle().startswith("Actuator forces")
    plt.close(fig)


def test_bad_arrays_give_invalid_parameter(aggressive_run):
    traj, tau, parasitic = aggressive_run
    t, error, energy, work = _simulation_like()
    bad = [
        (lambda: plots.forces_figure(traj.t, tau[:, :2], traj.a), "force"),
        (lambda: plots.forces_figure(traj.t, tau, traj.a[:-1]), "a"),
        (lambda: plots.forces_figure(traj.t, tau, traj.a, torque=tau[:10]), "torque"),
        (lambda: plots.forces_figure(np.where(traj.t > 1, np.nan, traj.t), tau, traj.a), "t"),
        (lambda: plots.parasitic_figure(traj.t, parasitic[:, 0]), "parasitic"),
        (lambda: plots.parasitic_figure([], parasitic), "t"),
        (lambda: simulation_figure(t, error, energy[:-1], work), "energy"),
        (lambda: simulation_figure(t, error, energy, work, dissipated=work[:3]), "dissipated"),
        (lambda: simulation_figure(t, "x", energy, work), "error"),
    ]
    for make, name in bad:
        with pytest.raises(InvalidParameter, match=rf"parameter {name} ") as info:
            make()
        assert isinstance(info.value, Psp3Error)


def test_workspace_cells_are_centred_on_the_samples():
    import matplotlib.pyplot as plt
    from matplotlib.collections import QuadMesh

    th = np.radians([-30.0, -10.0, 0.0, 25.0])  # not even uniform
    ph = np.radians(np.linspace(-40, 40, 9))
    ws = task_space_map(z=np.linspace(0.3, 0.7, 5), theta=th, phi=ph)
    fig = workspace_figure(ws)
    try:
        meshes = [c for ax in fig.axes if ax.get_title().startswith("z =")
                  for c in ax.collections if isinstance(c, QuadMesh)]
        assert len(meshes) == 3
        corners = meshes[0].get_coordinates()  # (n_theta + 1, n_phi + 1, 2) [deg]
        centres_phi = 0.5 * (corners[0, 1:, 0] + corners[0, :-1, 0])
        np.testing.assert_allclose(centres_phi, np.degrees(ph), atol=1e-9)
        assert np.all((corners[:-1, 0, 1] < np.degrees(th)) & (np.degrees(th)
                                                                < corners[1:, 0, 1]))
        _check_axes(fig)
    finally:
        plt.close(fig)
    for grid in ({"resolution": 1}, {"z": [0.5, 0.6], "theta": [0.1], "phi": [0.0, 0.2]}):
        plt.close(workspace_figure(task_space_map(**grid)))  # degenerate grids still draw
