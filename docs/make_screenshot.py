"""Regenerate docs/robot.png, the README's picture of the robot, by a headless browser.

The robot is shown in a tilted pose (theta = -15 deg, phi = 10 deg, z = 0.5 m) with the static
actuator forces (arrows, 5 mm/N) and the platform frame, exactly as ``psp3 view --task 0.5 -15
10 --show-forces --show-frames`` shows it. The scene is exported to a self-contained HTML page
(without meshcat's control panel) and photographed by headless chromium with software WebGL.

Usage (from the repository's top folder, with chromium installed)::

    python docs/make_screenshot.py [--output docs/robot.png] [--browser /usr/bin/chromium]
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # run from a checkout without installing

import noc  # noqa: E402
from psp3_pin import Psp3  # noqa: E402
from psp3_pin.viz import Psp3Viewer  # noqa: E402

TASK = (0.5, math.radians(-15.0), math.radians(10.0))  # z [m], theta, phi [rad]
WIDTH, HEIGHT = 800, 600
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-unsafe-swiftshader", "--virtual-time-budget=1500"]


def find_browser(given: str | None) -> str:
    """The chromium executable: ``given``, else chromium on PATH, else /usr/bin/chromium."""
    for candidate in (given, shutil.which("chromium"), "/usr/bin/chromium"):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    sys.exit("chromium not found: apt-get install -y chromium, or give --browser PATH")


def render(browser: str, html: Path, png: Path, profile: Path) -> None:
    """Screenshot ``html`` into ``png`` with headless chromium (60 s at most)."""
    cmd = [browser, *FLAGS, f"--user-data-dir={profile}", f"--screenshot={png}",
           f"--window-size={WIDTH},{HEIGHT}", html.as_uri()]
    proc = subprocess.run(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, timeout=60, check=False)
    if not png.is_file():
        sys.exit("chromium made no screenshot:\n" + proc.stderr.decode(errors="replace")[-2000:])


def main() -> None:
    """Export the pose, photograph it, move the picture into place."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--output", type=Path, default=HERE / "robot.png")
    parser.add_argument("--browser", help="chromium executable (default: chromium on PATH)")
    args = parser.parse_args()
    browser = find_browser(args.browser)

    robot = Psp3()
    a = robot.inverse_kinematics(*TASK).a
    zero = np.zeros(3)
    forces = noc.inverse_dynamics(robot.chain(), a, zero, zero)  # static forces [N]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        html, png = tmp / "robot.html", tmp / "robot.png"
        with Psp3Viewer(robot) as viewer:
            viewer.display(a, forces=forces, show_frames=True)
            viewer.frame_camera(aspect=WIDTH / HEIGHT)  # frame the tilted pose
            viewer.export_html(html, title="psp3: the 3-PSP robot", controls=False)
        render(browser, html, png, tmp / "profile")
        shutil.copyfile(png, args.output.with_suffix(".png.tmp"))
        os.replace(args.output.with_suffix(".png.tmp"), args.output)
    print(f"wrote {args.output} (a = {np.round(a, 4)} m, forces = {np.round(forces, 3)} N)")


if __name__ == "__main__":
    main()
