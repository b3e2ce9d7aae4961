"""Whether the gl backend can run here: tests that need it skip on a user's machine without an
OpenGL context but FAIL in CI (CI=true), where .ci/run installs Mesa's EGL and llvmpipe and a
missing context is a broken setup."""

from __future__ import annotations

import os

import pytest


def gl_or_skip() -> str:
    """'gl', or skip the test (fail it in CI) saying why there is no context."""
    from engine.backends import backend_class

    ok, why = backend_class("gl").availability()
    if not ok:
        if os.environ.get("CI"):
            pytest.fail(f"no OpenGL context in CI: {why}")
        pytest.skip(f"no OpenGL context here: {why}")
    return "gl"


def gl_usable() -> bool:
    """True when gl runs here; in CI a missing context fails the calling test instead."""
    from engine.backends import backend_class

    ok, why = backend_class("gl").availability()
    if not ok and os.environ.get("CI"):
        pytest.fail(f"no OpenGL context in CI: {why}")
    return ok
