"""A pyglet window's events as Dear ImGui input, for the Menu panel.

imgui-bundle's pyglet backend does this too, but its module imports its PyOpenGL renderer, and
PyOpenGL's import alone took 0.2 s of the window's first frame (the panel draws through moderngl,
engine/window/imgui_draw.py).  What ImGui needs is small: key presses and releases as ImGui keys
(with the Ctrl / Shift / Alt / Super modifier state), typed characters, the mouse's position
(ImGui counts y down from the top), buttons and wheel, the display size and framebuffer scale,
the clipboard, and the mouse cursor shape ImGui asks for.
"""

from __future__ import annotations

import string

from imgui_bundle import imgui
from pyglet.window import Window, key, mouse

#: pyglet key names -> ImGui key names, beside letters, digits, keypad digits and F1-F12
_NAMED = {
    "TAB": "tab", "BACKSPACE": "backspace", "RETURN": "enter", "ESCAPE": "escape",
    "INSERT": "insert", "DELETE": "delete", "SPACE": "space", "LEFT": "left_arrow",
    "RIGHT": "right_arrow", "UP": "up_arrow", "DOWN": "down_arrow", "PAGEUP": "page_up",
    "PAGEDOWN": "page_down", "HOME": "home", "END": "end", "NUM_ENTER": "keypad_enter",
    "NUM_DECIMAL": "keypad_decimal", "NUM_DIVIDE": "keypad_divide",
    "NUM_MULTIPLY": "keypad_multiply", "NUM_SUBTRACT": "keypad_subtract", "NUM_ADD": "keypad_add",
    "NUM_EQUAL": "keypad_equal", "LCTRL": "left_ctrl", "RCTRL": "right_ctrl",
    "LSHIFT": "left_shift", "RSHIFT": "right_shift", "LALT": "left_alt", "RALT": "right_alt",
    "LCOMMAND": "left_super", "RCOMMAND": "right_super", "LWINDOWS": "left_super",
    "RWINDOWS": "right_super", "GRAVE": "grave_accent", "MINUS": "minus", "EQUAL": "equal",
    "BRACKETLEFT": "left_bracket", "BRACKETRIGHT": "right_bracket", "BACKSLASH": "backslash",
    "SEMICOLON": "semicolon", "APOSTROPHE": "apostrophe", "COMMA": "comma", "PERIOD": "period",
    "SLASH": "slash", "PRINT": "print_screen", "PAUSE": "pause", "CAPSLOCK": "caps_lock",
    "NUMLOCK": "num_lock", "SCROLLLOCK": "scroll_lock", "MENU": "menu",
}

#: the modifier each side's key holds down as well
_MODIFIER = {"left_ctrl": "mod_ctrl", "right_ctrl": "mod_ctrl", "left_shift": "mod_shift",
             "right_shift": "mod_shift", "left_alt": "mod_alt", "right_alt": "mod_alt",
             "left_super": "mod_super", "right_super": "mod_super"}

_BUTTONS = {mouse.LEFT: 0, mouse.RIGHT: 1, mouse.MIDDLE: 2}

#: ImGui's cursor shapes -> pyglet's system cursors
_CURSORS = {
    imgui.MouseCursor_.arrow: None,  # the default cursor
    imgui.MouseCursor_.text_input: Window.CURSOR_TEXT,
    imgui.MouseCursor_.resize_all: Window.CURSOR_SIZE,
    imgui.MouseCursor_.resize_ns: Window.CURSOR_SIZE_UP_DOWN,
    imgui.MouseCursor_.resize_ew: Window.CURSOR_SIZE_LEFT_RIGHT,
    imgui.MouseCursor_.resize_nesw: Window.CURSOR_SIZE_DOWN_LEFT,
    imgui.MouseCursor_.resize_nwse: Window.CURSOR_SIZE_DOWN_RIGHT,
    imgui.MouseCursor_.hand: Window.CURSOR_HAND,
}


def key_table() -> dict[int, tuple]:
    """pyglet key code -> (ImGui key, ImGui modifier key or None)."""
    pairs = [(c, c.lower()) for c in string.ascii_uppercase]
    pairs += [(f"_{d}", f"_{d}") for d in range(10)]
    pairs += [(f"NUM_{d}", f"keypad{d}") for d in range(10)]
    pairs += [(f"F{n}", f"f{n}") for n in range(1, 13)]
    pairs += list(_NAMED.items())
    table = {}
    for ours, theirs in pairs:
        code = getattr(key, ours, None)
        if code is not None and hasattr(imgui.Key, theirs):
            modifier = _MODIFIER.get(theirs)
            table[code] = (getattr(imgui.Key, theirs),
                           getattr(imgui.Key, modifier) if modifier else None)
    return table


class PygletInput:
    """Feeds ImGui's io from ``window``'s events (pushed as handlers of the window, so they run
    before the window's own: the window asks the panel whether it wants the mouse or the keys)."""

    def __init__(self, window):
        self.window = window
        self.io = imgui.get_io()
        self.io.backend_flags |= imgui.BackendFlags_.has_mouse_cursors
        self.keys = key_table()
        self._cursor = None  # the shape last set (None: not yet)
        self.on_resize(*window.get_size())
        platform = imgui.get_platform_io()
        platform.platform_get_clipboard_text_fn = lambda _ctx: window.get_clipboard_text()
        platform.platform_set_clipboard_text_fn = \
            lambda _ctx, text: window.set_clipboard_text(text)
        window.push_handlers(self.on_key_press, self.on_key_release, self.on_text,
                             self.on_mouse_motion, self.on_mouse_drag, self.on_mouse_press,
                             self.on_mouse_release, self.on_mouse_scroll, self.on_resize)

    # ------------------------------------------------------------ events

    def _key(self, symbol: int, down: bool) -> None:
        found = self.keys.get(symbol)
        if found is None:
            return
        imgui_key, modifier = found
        self.io.add_key_event(imgui_key, down)
        if modifier is not None:
            self.io.add_key_event(modifier, down)

    def on_key_press(self, symbol, modifiers):
        self._key(symbol, True)

    def on_key_release(self, symbol, modifiers):
        self._key(symbol, False)

    def on_text(self, text):
        for char in text:
            self.io.add_input_character(ord(char))

    def on_mouse_motion(self, x, y, dx, dy):
        self.io.add_mouse_pos_event(x, self.io.display_size.y - y)

    def on_mouse_drag(self, x, y, dx, dy, buttons, modifiers):
        for button, index in _BUTTONS.items():
            if buttons & button:
                self.io.add_mouse_button_event(index, True)
        self.on_mouse_motion(x, y, dx, dy)

    def on_mouse_press(self, x, y, button, modifiers):
        self.on_mouse_motion(x, y, 0, 0)  # where it was pressed, before the press
        if button in _BUTTONS:
            self.io.add_mouse_button_event(_BUTTONS[button], True)

    def on_mouse_release(self, x, y, button, modifiers):
        self.on_mouse_motion(x, y, 0, 0)
        if button in _BUTTONS:
            self.io.add_mouse_button_event(_BUTTONS[button], False)

    def on_mouse_scroll(self, x, y, scroll_x, scroll_y):
        self.io.add_mouse_wheel_event(scroll_x, scroll_y)

    def on_resize(self, width, height):
        """The display's size in window units and the framebuffer's pixels per unit."""
        self.io.display_size = (width, height)
        fb_width, fb_height = self.window.get_framebuffer_size()
        if width > 0 and height > 0:
            self.io.display_framebuffer_scale = (fb_width / width, fb_height / height)

    # ------------------------------------------------------------ after each frame

    def update_cursor(self) -> None:
        """The mouse cursor shape ImGui wants over its widgets (hidden where it asks)."""
        if self.io.config_flags & imgui.ConfigFlags_.no_mouse_cursor_change:
            return
        wanted = imgui.get_mouse_cursor()
        if wanted == self._cursor:
            return
        self._cursor = wanted
        window = self.window
        if wanted == imgui.MouseCursor_.none:
            window.set_mouse_visible(False)
            return
        window.set_mouse_visible(True)
        name = _CURSORS.get(wanted)
        window.set_mouse_cursor(window.get_system_mouse_cursor(name) if name else None)

    def detach(self) -> None:
        self.window.remove_handlers(self.on_key_press, self.on_key_release, self.on_text,
                                    self.on_mouse_motion, self.on_mouse_drag,
                                    self.on_mouse_press, self.on_mouse_release,
                                    self.on_mouse_scroll, self.on_resize)
