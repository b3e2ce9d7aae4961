"""The window's input: held keys for the camera, toggle keys, mouse drag, wheel and picking.

Events the Menu panel takes (a click on it, keys typed into one of its fields) stop here: the
panel must never pick through itself or move the camera.
"""

from __future__ import annotations

import numpy as np

from engine.ecs.cameras import Inputs
from engine.window.keys import TOGGLE_KEYS, HeldKeys


class InputHandler:
    """pyglet event handlers (mixed into the pyglet window)."""

    panel = None

    def init_input(self, key_module, controller) -> None:
        self.controller = controller
        self.keys = HeldKeys(key_module)
        self._toggles = {getattr(key_module, name): method for name, method in TOGGLE_KEYS.items()}
        self.drag, self.wheel = [0.0, 0.0], 0.0

    @property
    def held(self) -> set[str]:
        return self.keys.actions

    def step(self, dt: float) -> None:
        """Advance the camera and the scene clock by dt seconds of real time."""
        if self.panel is not None and self.panel.wants_keyboard():
            self.keys.clear()  # typing into a field: the camera keys are text now
        self.controller.update(dt, Inputs(self.held, tuple(self.drag), self.wheel))
        self.drag, self.wheel = [0.0, 0.0], 0.0
        if self.scene.camera.kind == "thirdperson":
            self.scene.set_player_matrix(self.controller.player_matrix())
        if not self.paused:
            self.t += dt * self.time_scale

    def move_camera(self, position=None, look_at=None) -> None:
        """Put the camera somewhere (the panel's Camera Options); the controller follows."""
        camera = self.scene.camera
        if position is not None:
            camera.position = np.asarray(position, float)
        if look_at is not None:
            camera.look_at = np.asarray(look_at, float)
        self.controller.sync_from_camera()
        if camera.kind == "thirdperson":
            self.scene.set_player_matrix(self.controller.player_matrix())

    def _panel_takes(self, device: str) -> bool:
        if self.panel is None or not self.show_hud:  # hidden (U): it takes nothing
            return False
        return self.panel.wants_keyboard() if device == "keyboard" else self.panel.wants_mouse()

    def on_key_press(self, symbol, modifiers):
        if self._panel_takes("keyboard"):
            return
        if self.keys.holds(symbol):
            self.keys.press(symbol, modifiers)
            return
        method = self._toggles.get(symbol)
        if method is not None:
            getattr(self, method)()

    def on_key_release(self, symbol, modifiers):
        self.keys.release(symbol)  # also while the panel has the keyboard: a key never sticks

    def on_deactivate(self):
        """Focus lost: the releases of the keys held now go to another window."""
        self.keys.clear()
        if self.panel is not None:
            self.panel.focus_lost()

    def on_mouse_drag(self, x, y, dx, dy, buttons, modifiers):
        if self._panel_takes("mouse"):
            return
        self.drag[0] += dx
        self.drag[1] -= dy  # pyglet's y goes up; drags are in screen terms

    def on_mouse_scroll(self, x, y, scroll_x, scroll_y):
        if self._panel_takes("mouse"):
            return
        self.wheel += scroll_y

    def on_mouse_press(self, x, y, button, modifiers):
        """Pick: pyglet's (x, y) has y up from the bottom; the id buffer is top row first,
        so the row is height - 1 - y (the original read height - y, one row off)."""
        if self._backend is None or self._panel_takes("mouse"):
            return
        w, h = self.get_framebuffer_size()
        sx, sy = w / max(self.width, 1), h / max(self.height, 1)  # HiDPI: pixels per point
        hit = self.scene.pick(int(x * sx), int(h - 1 - y * sy), self._backend.read_ids())
        self.select(hit.entity if hit is not None else None)
