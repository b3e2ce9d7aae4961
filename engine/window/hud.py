"""The window's text overlays: the HUD (when the Menu panel is off or not installed), the F1 help,
and short messages such as where a screenshot went."""

from __future__ import annotations

import time

from engine.window.keys import HELP

MESSAGE_SECONDS = 4.0


class TextOverlays:
    """pyglet labels drawn over the frame (mixed into the pyglet window)."""

    def init_overlays(self, panel_hint: str) -> None:
        # the labels are made when first drawn: the first one loads a font (0.06 s), which a
        # window with the panel never needs unless the panel is hidden
        self._hud = self._help = None
        self._help_back = None  # the help's dark box, made when the help is first shown
        self.panel_hint = panel_hint  # how to get the panel ('' when it is there)
        self._message, self._message_until = "", 0.0

    @property
    def hud(self):
        if self._hud is None:
            import pyglet

            self._hud = pyglet.text.Label("", x=8, y=8, font_size=11, multiline=True,
                                          width=900, anchor_y="bottom")
        return self._hud

    @property
    def help(self):
        if self._help is None:
            import pyglet

            self._help = pyglet.text.Label(HELP, x=8, y=self.height - 8, font_size=10,
                                           multiline=True, width=900, anchor_y="top",
                                           font_name="monospace")
        return self._help

    def say(self, message: str) -> None:
        """Show ``message`` in the HUD or the panel for a few seconds."""
        self._message, self._message_until = message, time.monotonic() + MESSAGE_SECONDS

    @property
    def message(self) -> str:
        return self._message if time.monotonic() < self._message_until else ""

    def hud_text(self) -> str:
        lines = self.status_lines(self.fps, self.backend_label())
        if self.message:
            lines.append(self.message)
        if self.panel_hint:
            lines.append(f"for the Menu panel: {self.panel_hint}")
        return "\n".join(lines)

    def draw_text_overlays(self, with_hud: bool) -> None:
        if with_hud:
            self.hud.text = self.hud_text()
            self.hud.draw()
        if self.show_help:  # on a dark box, beside the panel when it is shown
            left = 8
            if self.panel is not None and self.show_hud and "Menu" in self.panel.rects:
                left = int(self.panel.rects["Menu"][2]) + 12
            self.help.x, self.help.y = left + 6, self.get_size()[1] - 14
            self.help.width = max(200, self.get_size()[0] - left - 24)  # wraps what is wider
            if self._help_back is None:
                import pyglet

                self._help_back = pyglet.shapes.Rectangle(0, 0, 1, 1, color=(0, 0, 0, 190))
            back = self._help_back
            back.x, back.width = left, self.help.content_width + 12
            back.height = self.help.content_height + 12
            back.y = self.get_size()[1] - 8 - back.height
            back.draw()
            self.help.draw()
