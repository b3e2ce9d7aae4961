"""Ctrl-C and SIGTERM are not lost where Python drops a handler's exception
(engine.core.interrupts): inside a ``__del__`` the exception is only reported as ignored, and
an ``engine render --workers 3`` told to stop went on drawing.  The handler keeps the signal,
each frame drawn raises it again, and the command-line tool ends as it would have."""

from __future__ import annotations

import signal
import sys

import pytest

from engine.core import interrupts
from engine.core.errors import Terminated


class _RaisesInDel:
    """Runs the tools' handler as Python would if the signal came during this __del__."""

    def __init__(self, signum):
        self.signum = signum

    def __del__(self):
        interrupts.handler(self.signum, None)


def _dropped(signum, monkeypatch) -> list:
    """Let the handler's exception be dropped in a __del__; what Python reported as ignored."""
    ignored = []
    monkeypatch.setattr(sys, "unraisablehook", lambda info: ignored.append(info.exc_type))
    _RaisesInDel(signum)  # collected at once: its exception goes to sys.unraisablehook
    return ignored


@pytest.mark.parametrize("signum, kind", [(signal.SIGTERM, Terminated),
                                          (signal.SIGINT, KeyboardInterrupt)])
def test_a_signal_python_dropped_is_raised_at_the_next_check(monkeypatch, signum, kind):
    try:
        assert _dropped(signum, monkeypatch) == [kind]
        with pytest.raises(kind) as caught:
            interrupts.check()
        assert (caught.type is Terminated) == (signum == signal.SIGTERM)
        with pytest.raises(kind):  # until the tool has it, each check raises it again
            interrupts.check()
    finally:
        interrupts.taken()
    interrupts.check()  # taken: nothing pending


def test_engine_render_ends_on_a_sigterm_python_dropped(examples, tmp_path, monkeypatch,
                                                        capsys):
    """The handler's exception dropped inside a __del__ during the second frame: the next
    frame raises it, and ``engine render`` ends as terminated (143), leaving no frame."""
    from engine.cli import main
    from engine.render import offscreen

    frames, build = [], offscreen.build_frame

    def build_dropping(scene, *args, **kwargs):
        frames.append(1)
        if len(frames) == 2:
            assert _dropped(signal.SIGTERM, monkeypatch) == [Terminated]
        return build(scene, *args, **kwargs)

    monkeypatch.setattr(offscreen, "build_frame", build_dropping)
    out = tmp_path / "out"
    out.mkdir()
    code = main(["render", str(examples / "animation.xml"), "-o", str(out / "f_%03d.png"),
                 "--frames", "6", "--size", "64x48", "--backend", "soft"])
    assert code == 143
    assert capsys.readouterr().err.strip().splitlines()[-1] == "engine: terminated"
    assert len(frames) == 2  # the third frame did not start
    assert not list(out.iterdir())
    interrupts.check()  # the tool took it


def test_a_command_that_finishes_with_a_dropped_signal_still_says_so(monkeypatch, capsys):
    """A signal dropped after the last frame is the tool's too: Ctrl-C, 130."""
    from engine import cli

    def command(args):
        _dropped(signal.SIGINT, monkeypatch)
        return 0

    monkeypatch.setattr(cli, "cmd_backends", command)  # what build_parser binds to "backends"
    assert cli.main(["backends"]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "engine: interrupted"
    interrupts.check()
