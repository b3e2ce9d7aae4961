"""The Menu panel: the original engine's Dear ImGui window, and what users of engines expect
beyond it.

The original's "Menu" showed the frame rate, rendered / total entities, the selected entity's
name, six "Render Options" checkboxes and a "Camera Options" position field.  This one adds
levels of detail, the shading and texture-filter modes, a time slider with pause and speed, and
the scene's named entities as a list: clicking one selects it as picking does.

Dear ImGui comes from ``imgui-bundle`` (the ``panel`` extra); it takes the window's events
(engine/window/imgui_input.py) and draws through moderngl in the window's own GL context
(engine/window/imgui_draw.py).  Where it is not installed the window keeps its text HUD
and says how to get the panel (``available``).  The window asks ``wants_mouse`` and
``wants_keyboard`` before acting on an event, so a click on the panel never picks through it and
keys typed into a field never move the camera.
"""

from __future__ import annotations

import re
import time

from engine.core.frame import SHADING_MODES, TEXTURE_FILTERS
from engine.window.view import TIME_SCALES, longest_period

INSTALL_HINT = "pip install 'cg-scene-engine[panel]'"
#: the original's six Render Options: (label, the window's toggle, whether it is on)
RENDER_OPTIONS = (
    ("fill polygons", "toggle_fill", lambda w: w.filled()),
    ("back-face culling", "toggle_cull", lambda w: w.options.cull_back),
    ("axes", "toggle_axes", lambda w: w.options.axes),
    ("bounding spheres", "toggle_bounds", lambda w: w.options.bounds),
    ("animation lines", "toggle_curves", lambda w: w.options.curves),
    ("normals", "toggle_normals", lambda w: w.options.normals),
    ("levels of detail", "toggle_lod", lambda w: w.options.lod),
)
LIST_ROWS = 8


def available() -> str:
    """'' when the panel can be shown, else why not (with how to get it)."""
    try:
        from imgui_bundle import imgui  # noqa: F401
    except Exception as exc:  # noqa: BLE001 - missing, or broken
        return f"the Menu panel needs imgui-bundle ({INSTALL_HINT}): " \
               f"{type(exc).__name__}: {exc}"
    return ""


def _natural(name: str) -> list:
    """Sort key: "Asteroid 2" before "Asteroid 10"."""
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", name)]


class MenuPanel:
    """The panel of one window: ``draw()`` once a frame, after the scene."""

    def __init__(self, window):
        from imgui_bundle import imgui

        from engine.window.imgui_draw import ModernglRenderer, context_over_window

        self.imgui, self.window = imgui, window
        self.context = imgui.create_context()
        imgui.set_current_context(self.context)  # create_context does so only for the first
        imgui.get_io().set_ini_filename("")  # never write imgui.ini into the user's folder
        style = imgui.get_style()  # compact: the whole panel fits a 512-pixel-high window
        style.item_spacing, style.frame_padding = (6.0, 3.0), (4.0, 2.0)
        window.switch_to()
        self._own_ctx = None  # soft draws no GL: the panel's moderngl context is its own
        ctx = window.ctx
        try:
            if ctx is None:
                ctx = self._own_ctx = context_over_window()
            self.renderer = ModernglRenderer(window, ctx)
        except Exception:  # the window shows its text HUD: nothing of the panel kept
            if self._own_ctx is not None:
                self._own_ctx.release()
            imgui.destroy_context(self.context)
            raise
        self.rects: dict[str, tuple[float, float, float, float]] = {}  # label -> x0 y0 x1 y1
        self.names = sorted(((name, e) for e, name in window.scene.name_of.items() if name),
                            key=lambda item: _natural(item[0]))
        self.filter, self._shown = "", self.names
        self.period = max(longest_period(window.scene), 1.0)
        self._clock = time.perf_counter()

    # ----------------------------------------------------------- what the window asks

    def wants_mouse(self) -> bool:
        self.imgui.set_current_context(self.context)
        return bool(self.imgui.get_io().want_capture_mouse)

    def wants_keyboard(self) -> bool:
        self.imgui.set_current_context(self.context)
        return bool(self.imgui.get_io().want_capture_keyboard)

    def close(self) -> None:
        self.imgui.set_current_context(self.context)
        self.renderer.shutdown()
        self.imgui.destroy_context(self.context)
        if self._own_ctx is not None:
            self._own_ctx.release()

    # ----------------------------------------------------------- drawing

    def focus_lost(self) -> None:
        """The window lost the focus: imgui's held keys and buttons are up too."""
        self.imgui.set_current_context(self.context)
        self.imgui.get_io().add_focus_event(False)

    def draw(self, fps: float, backend: str, message: str = "", shown: bool = True) -> None:
        """One frame of the panel.  Hidden (U), it still runs an empty frame: imgui takes the
        events queued meanwhile, and stops claiming the mouse and the keyboard."""
        imgui = self.imgui
        imgui.set_current_context(self.context)
        now = time.perf_counter()
        imgui.get_io().delta_time = max(now - self._clock, 1e-4)
        self._clock = now
        self.rects = {}
        imgui.new_frame()
        if not shown:
            imgui.end_frame()
            return
        imgui.set_next_window_pos((8, 8), imgui.Cond_.first_use_ever)
        imgui.set_next_window_bg_alpha(0.85)
        expanded, _ = imgui.begin("Menu", None, imgui.WindowFlags_.always_auto_resize)
        if expanded:
            self._contents(fps, backend, message)
        self._mark("Menu", window=True)
        imgui.end()
        imgui.render()
        self.renderer.render(imgui.get_draw_data())

    def _mark(self, label: str, window: bool = False) -> None:
        """Keep where a widget (or the panel) was drawn, in window pixels from the top left:
        for the tests that click it and the window test that masks it."""
        imgui = self.imgui
        if window:
            (x, y), (w, h) = imgui.get_window_pos(), imgui.get_window_size()
            self.rects[label] = (x, y, x + w, y + h)
        else:
            lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
            self.rects[label] = (lo.x, lo.y, hi.x, hi.y)

    def _contents(self, fps: float, backend: str, message: str) -> None:
        imgui, win = self.imgui, self.window
        scene = win.scene
        imgui.text(f"FPS {fps:.0f}   ({backend} backend)")
        imgui.text(f"rendered / total entities: {scene.drawn_models} / {scene.total_models}")
        imgui.text(f"selected: {win.picked or '(none)'}")
        if message:
            imgui.text_colored((1.0, 0.85, 0.3, 1.0), message)
        if self._header("Render Options", opened=True):
            for label, toggle, is_on in RENDER_OPTIONS:
                changed, _ = imgui.checkbox(label, is_on(win))
                self._mark(label)
                if changed:
                    getattr(win, toggle)()
            self._choice("shading", SHADING_MODES, "shading")
            self._choice("texture filter", TEXTURE_FILTERS, "texture_filter")
        if self._header("Camera Options", opened=True):
            for label, attr in (("position", "position"), ("look at", "look_at")):
                value = [float(v) for v in getattr(scene.camera, attr)]
                changed, value = imgui.input_float3(label, value, "%.3f")
                self._mark(label)
                if changed:
                    win.move_camera(**{attr: value})
        if self._header("Time"):
            changed, t = imgui.slider_float("t (s)", win.t, 0.0, self.period, "%.2f")
            self._mark("t (s)")
            if changed:
                win.t = float(t)
            changed, _ = imgui.checkbox("pause", win.paused)
            self._mark("pause")
            if changed:
                win.toggle_pause()
            imgui.same_line()
            imgui.set_next_item_width(90)
            labels = [f"x{s:g}" for s in TIME_SCALES]
            opened = imgui.begin_combo("speed", labels[win.scale_index])
            if not opened:
                self._mark("speed")
            if opened:
                for index, label in enumerate(labels):
                    if imgui.selectable(label, index == win.scale_index)[0]:
                        win.scale_index = index
                    self._mark(f"speed:{label}")
                imgui.end_combo()
        if self.names and self._header(f"Entities ({len(self.names)} named)"):
            self._entity_list()

    def _header(self, label: str, opened: bool = False) -> bool:
        imgui = self.imgui
        shown = imgui.collapsing_header(label, imgui.TreeNodeFlags_.default_open if opened else 0)
        self._mark(label)
        return shown

    def _choice(self, label: str, choices: tuple, attr: str) -> None:
        """A drop-down of a render option's choices (each item's place kept as label:choice)."""
        imgui, options = self.imgui, self.window.options
        imgui.set_next_item_width(120)
        current = getattr(options, attr)
        opened = imgui.begin_combo(label, current)
        if not opened:  # once open, the last item is the popup's
            self._mark(label)
        if opened:
            for choice in choices:
                if imgui.selectable(choice, choice == current)[0]:
                    setattr(options, attr, choice)
                self._mark(f"{label}:{choice}")
            imgui.end_combo()

    def _entity_list(self) -> None:
        """The named entities, filtered by what is typed above them, drawn only where the list
        shows them (4016 names cost nothing)."""
        imgui, win = self.imgui, self.window
        imgui.set_next_item_width(200)
        changed, self.filter = imgui.input_text("filter", self.filter)
        self._mark("filter")
        if changed:
            wanted = self.filter.lower()
            self._shown = [item for item in self.names if wanted in item[0].lower()]
        shown = self._shown
        rows = max(1, min(LIST_ROWS, len(shown)))
        height = imgui.get_text_line_height_with_spacing() * rows + 8
        if imgui.begin_list_box("##entities", (260, height)):
            clipper = imgui.ListClipper()
            clipper.begin(len(shown))
            while clipper.step():
                for name, entity in shown[clipper.display_start:clipper.display_end]:
                    imgui.push_id(int(entity))
                    clicked, _ = imgui.selectable(name, win.selected == entity)
                    self._mark(f"entity:{name}")
                    imgui.pop_id()
                    if clicked:
                        win.select(entity)
            imgui.end_list_box()
