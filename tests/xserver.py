"""A private Xvfb display for the tests that open real windows, and reading what it shows.

What a window test compares is the X server's pixels (``import -window``), never the backend's
own buffers: a window that draws nothing must fail.  Needs Xvfb, xdotool and ImageMagick's
``import`` (.ci/run installs them); without them the tests skip, and fail in CI.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import time

import numpy as np
import pytest

TOOLS = ("Xvfb", "xdotool", "import")


def tools_or_skip() -> None:
    missing = [tool for tool in TOOLS if shutil.which(tool) is None]
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"window tests in CI need {', '.join(missing)}")
        pytest.skip(f"not installed: {', '.join(missing)}")


class XServer:
    """``Xvfb`` on a free display number, with the environment that points at it."""

    def __init__(self, size: str = "1280x1024x24"):
        read, write = os.pipe()
        self.proc = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", size,
                                      "-nolisten", "tcp"], pass_fds=(write,),
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(write)
        with os.fdopen(read) as pipe:
            number = pipe.readline().strip()
        if not number:
            self.close()
            raise RuntimeError("Xvfb did not start")
        self.display = f":{number}"
        self.env = {k: v for k, v in os.environ.items() if k != "WAYLAND_DISPLAY"}
        self.env["DISPLAY"] = self.display

    def run(self, *command: str, timeout: float = 30) -> str:
        done = subprocess.run(command, env=self.env, capture_output=True, text=True,
                              timeout=timeout)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(command)}: {done.stderr.strip()}")
        return done.stdout

    def find_window(self, name: str, timeout: float = 60) -> str:
        """The id of the first window whose title contains ``name``, once it is mapped."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                found = self.run("xdotool", "search", "--onlyvisible", "--name", name).split()
            except RuntimeError:
                found = []
            if found:
                return found[0]
            time.sleep(0.2)
        raise TimeoutError(f"no window named {name!r} appeared in {timeout:g} s")

    def capture(self, window: str) -> np.ndarray:
        """The window's pixels as the X server holds them: (h, w, 3) uint8, top row first."""
        from PIL import Image

        data = subprocess.run(["import", "-window", window, "png:-"], env=self.env,
                              capture_output=True, timeout=30, check=True).stdout
        return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))

    def close(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
