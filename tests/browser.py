"""Headless Chromium for the tests that look at a page as a student's browser shows it."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def chromium() -> str:
    """The browser's executable; a missing browser fails the test (it is never skipped)."""
    for name in _NAMES:
        exe = shutil.which(name)
        if exe:
            return exe
    pytest.fail(
        "headless Chromium is needed to check pages as a browser shows them: "
        "install it (Debian: apt-get install -y chromium); .ci/run installs it"
    )


def screenshot(page: Path, out: Path, size=(480, 320), wait_ms: int = 1500) -> np.ndarray:
    """Open ``page`` (a local file) in headless Chromium and return its screenshot, (H, W, 3).

    ``wait_ms`` is virtual time: the page's scripts and animations run that long before
    the picture is taken, however busy the machine is.
    """
    from PIL import Image

    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="chromium-") as profile:
        result = subprocess.run(
            [
                chromium(),
                "--headless",
                "--no-sandbox",  # tests run as root in CI, where Chromium's sandbox cannot start
                "--disable-gpu",
                "--enable-unsafe-swiftshader",  # WebGL on the CPU: meshcat draws with WebGL
                "--hide-scrollbars",
                "--mute-audio",
                "--no-first-run",
                f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}",
                f"--virtual-time-budget={wait_ms}",
                f"--screenshot={out}",
                Path(page).resolve().as_uri(),
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
    assert out.exists(), f"Chromium wrote no screenshot:\n{result.stderr[-3000:]}"
    return np.asarray(Image.open(out).convert("RGB"))
