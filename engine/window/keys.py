"""The window's keys: one table that the F1 overlay, ``engine run --help`` and the README list,
and the held-key state that the camera controllers read.

Keys are named by their ``pyglet.window.key`` attribute, not imported from it: importing
``pyglet.window`` opens the display, and ``engine run --help`` must work without one.

Why held keys are tracked per physical key: X reports a key under the symbol its modifiers make
of it, at press and at release separately.  ``+`` is pressed as PLUS with Shift down and, when
Shift goes up first, released as EQUAL; a set of held symbols then keeps PLUS forever and the
camera zooms on its own.  So every symbol of one physical key maps to that key, a release under
any of them ends it, and losing the focus (where releases never arrive) ends every key.  On
other layouts a modifier can turn a key into a symbol of no table at all (a German ``/`` is
Shift+7, released as ``7`` when Shift goes up first): a release the table does not know ends
every key that was pressed with a modifier down.
"""

from __future__ import annotations

#: (keys, what they do): the help overlay, ``engine run --help`` and the README's table.
BINDINGS = (
    ("arrows, mouse drag", "orbit (orbital, third-person) or look around (free)"),
    ("[ /, + -, mouse wheel", "zoom in / out"),
    ("W A S D, Space, Shift", "move (free camera) or walk the player (third-person), up, down"),
    ("click", "pick: select the object under the cursor"),
    ("F", "fill / wireframe"),
    ("C", "back-face culling"),
    ("X", "axes"),
    ("L", "curves (animation paths)"),
    ("B", "bounding spheres"),
    ("N", "normals"),
    ("O", "levels of detail"),
    ("G", "Phong / Gouraud shading"),
    ("T", "texture filter (trilinear, bilinear, nearest)"),
    ("P", "pause"),
    (", .", "slower / faster time"),
    ("U", "Menu panel (or text HUD) on / off"),
    ("F1, H", "this help"),
    ("F12", "screenshot (PNG in the working folder)"),
    ("Esc", "quit"),
)


def help_text() -> str:
    """BINDINGS as aligned lines (the overlay and ``engine run --help``)."""
    width = max(len(keys) for keys, _ in BINDINGS)
    return "\n".join(f"{keys:<{width}}  {what}" for keys, what in BINDINGS)


HELP = help_text()

#: held action -> the physical keys that hold it, each a tuple of the symbols X may report for
#: it (the unmodified one first).
HELD_KEYS = {
    "up": (("UP",),), "down": (("DOWN",),), "left": (("LEFT",),), "right": (("RIGHT",),),
    "w": (("W",),), "a": (("A",),), "s": (("S",),), "d": (("D",),),
    "space": (("SPACE",),), "shift": (("LSHIFT",), ("RSHIFT",)),
    "zoom_in": (("BRACKETLEFT", "BRACELEFT"), ("EQUAL", "PLUS"), ("NUM_ADD",)),
    "zoom_out": (("SLASH", "QUESTION"), ("MINUS", "UNDERSCORE"), ("NUM_SUBTRACT",)),
}

#: toggle key -> the window method it calls (BINDINGS says what each does)
TOGGLE_KEYS = {
    "F": "toggle_fill", "C": "toggle_cull", "X": "toggle_axes", "L": "toggle_curves",
    "B": "toggle_bounds", "N": "toggle_normals", "O": "toggle_lod", "G": "next_shading",
    "T": "next_texture_filter", "P": "toggle_pause", "COMMA": "slower", "PERIOD": "faster",
    "U": "toggle_hud", "F1": "toggle_help", "H": "toggle_help", "F12": "screenshot",
    "ESCAPE": "close",
}


class HeldKeys:
    """The held actions, from press and release events of pyglet key symbols.

    ``key_module`` is ``pyglet.window.key`` (or anything with the same attribute names)."""

    def __init__(self, key_module):
        self._action = {}    # symbol -> action
        self._physical = {}  # symbol -> the physical key's first symbol
        for action, physical_keys in HELD_KEYS.items():
            for names in physical_keys:
                symbols = [getattr(key_module, n) for n in names if hasattr(key_module, n)]
                for symbol in symbols:
                    self._action[symbol] = action
                    self._physical[symbol] = symbols[0]
        self._down: dict[int, str] = {}  # physical key -> action, while held
        self._modified: set[int] = set()  # the physical keys pressed with a modifier down
        locks = sum(getattr(key_module, n, 0) for n in ("MOD_CAPSLOCK", "MOD_NUMLOCK",
                                                          "MOD_SCROLLLOCK"))
        self._locks = locks

    def holds(self, symbol: int) -> bool:
        """Whether ``symbol`` is one of the held-key actions' symbols."""
        return symbol in self._action

    def press(self, symbol: int, modifiers: int = 0) -> None:
        if symbol in self._action:
            physical = self._physical[symbol]
            self._down[physical] = self._action[symbol]
            if modifiers & ~self._locks:
                self._modified.add(physical)
            else:
                self._modified.discard(physical)

    def release(self, symbol: int) -> None:
        physical = self._physical.get(symbol)
        if physical is None:  # a symbol of no table: a modifier made it; end what it changed
            for key in self._modified:
                self._down.pop(key, None)
            self._modified.clear()
            return
        self._down.pop(physical, None)
        self._modified.discard(physical)

    def clear(self) -> None:
        """Every key up (focus lost, a text field took the keyboard)."""
        self._down.clear()
        self._modified.clear()

    @property
    def actions(self) -> set[str]:
        return set(self._down.values())
