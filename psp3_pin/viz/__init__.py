"""Seeing the robot and the numbers: figures (matplotlib) and the Meshcat viewer.

- :mod:`psp3_pin.viz.plots`: forces, positions and parasitic motion against time (the paper's
  Figure 3), and :func:`~psp3_pin.viz.plots.save`, which writes a figure safely;
- :mod:`psp3_pin.viz.simulation`: tracking error and energy balance of a simulation;
- :mod:`psp3_pin.viz.workspace`: the workspace map;
- :mod:`psp3_pin.viz.viewer`: :class:`Psp3Viewer`, a live Meshcat view with offline HTML
  export, drawn by :mod:`psp3_pin.viz.scene` in a server managed by
  :mod:`psp3_pin.viz._meshcat_server`.

matplotlib and meshcat are imported only when a figure or a viewer is made.
"""

from __future__ import annotations

from .plots import IMAGE_SUFFIXES, check_image_path, forces_figure, parasitic_figure, save
from .simulation import simulation_figure
from .viewer import MESHCAT_MISSING, Psp3Viewer
from .workspace import workspace_figure

__all__ = [
    "IMAGE_SUFFIXES",
    "MESHCAT_MISSING",
    "Psp3Viewer",
    "check_image_path",
    "forces_figure",
    "parasitic_figure",
    "save",
    "simulation_figure",
    "workspace_figure",
]
