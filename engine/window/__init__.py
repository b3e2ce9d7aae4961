"""``engine run``: a pyglet window that animates a scene, flies its camera, and shows the Menu
panel (Dear ImGui, the ``panel`` extra) or a text HUD.

Input is plain pyglet events, so tests dispatch them to a headless window
(``pyglet.options["headless"] = True``) and read the camera, the options and the pixels back;
the window test under Xvfb reads what the X server shows.  The parts: ``keys`` (the one key
table), ``view``, ``input``, ``present``, ``hud``, ``panel`` and ``app``.
"""

from engine.window.keys import HELP


def make_window_class():
    from engine.window.app import make_window_class as make

    return make()


def run(*args, **kwargs):
    from engine.window.app import run as run_window

    return run_window(*args, **kwargs)


__all__ = ["HELP", "make_window_class", "run"]
