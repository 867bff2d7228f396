"""Real-browser test helpers: headless chromium finds and photographs exported HTML pages.

:func:`find_chromium` (the ``chromium`` fixture of ``tests/conftest.py``) gives the browser's
path, or skips where it is not installed (a failure on CI, which must have it: ``.ci/run``
installs Debian's chromium).
"""

import os
import shutil
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader", "--window-size=800,600", "--virtual-time-budget=1500",
]


def on_ci() -> bool:
    """Whether the tests run on CI (the environment variable CI is set and not false)."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def find_chromium() -> str:
    """The path of chromium; a skip (a failure on CI) where it is not installed."""
    for candidate in (shutil.which("chromium"), "/usr/bin/chromium"):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    message = "chromium is not installed (apt-get install -y chromium): no real-browser test"
    if on_ci():
        pytest.fail(message + "; CI must have it")
    pytest.skip(message)


def _chromium(browser: str, html: Path, profile: Path, action: str, what: str
              ) -> tuple[bytes, bytes]:
    """Run headless chromium on a page (its own process group, killed after 60 s)."""
    cmd = [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", action,
           html.resolve().as_uri()]
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        return proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"chromium did not {what} within 60 s")


def screenshot(browser: str, html: Path, tmp_path: Path) -> np.ndarray:
    """An 800 x 600 screenshot of an HTML file by headless chromium, as RGB floats in [0, 1]."""
    import matplotlib.image

    png = tmp_path / f"{html.stem}.png"
    _, err = _chromium(browser, html, tmp_path / ("profile-" + html.stem),
                       f"--screenshot={png}", "finish its screenshot")
    assert png.is_file(), err.decode(errors="replace")[-2000:]
    image = matplotlib.image.imread(png)[..., :3]
    assert image.shape == (600, 800, 3)
    return image


def dump_dom(browser: str, html: Path, tmp_path: Path) -> str:
    """The DOM of a page after its scripts ran, by headless chromium."""
    out, _ = _chromium(browser, html, tmp_path / ("dom-" + html.stem), "--dump-dom",
                       "dump the page")
    return out.decode(errors="replace")
