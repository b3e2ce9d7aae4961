"""What the window shows and how time runs: render options, the clock, HUD flags, the selection.

Plain state with one method per toggle, so the keys (keys.TOGGLE_KEYS), the Menu panel and the
tests all change it the same way; nothing here imports pyglet.
"""

from __future__ import annotations

from dataclasses import replace

from engine.core.frame import SHADING_MODES, TEXTURE_FILTERS, RenderOptions

#: the time speeds that ``,`` and ``.`` step through
TIME_SCALES = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)


def _next(choices: tuple, current):
    """The choice after ``current``, round the end: a key that cycles a mode."""
    return choices[(choices.index(current) + 1) % len(choices)]


def _flips(option: str):
    """A toggle method: the render option ``option`` (a bool) turned over."""
    def toggle(self):
        setattr(self.options, option, not getattr(self.options, option))

    toggle.__name__ = f"toggle_{option}"
    return toggle


def longest_period(scene) -> float:
    """The longest period of the scene's timed steps in seconds (0 for a still scene): the
    range of the panel's time slider."""
    periods = [abs(s.period) for steps in scene.arrays.steps for s in steps
               if hasattr(s, "period")]
    return max(periods, default=0.0)


class ViewState:
    """The window's view of its scene (mixed into the pyglet window)."""

    def init_view(self, scene, options: RenderOptions | None, t: float = 0.0,
                  paused: bool = False) -> None:
        self.scene = scene
        # the window draws what is sampled and samples the rest between frames
        self.options = replace(options or RenderOptions(), progressive=True)
        self.t, self.paused, self.scale_index = float(t), paused, TIME_SCALES.index(1.0)
        self.show_hud, self.show_help = True, False
        self.picked, self.selected = "", None  # the selection's name and entity

    @property
    def time_scale(self) -> float:
        return TIME_SCALES[self.scale_index]

    def filled(self) -> bool:
        """Whether models are drawn filled now (``auto``: see engine.ecs.frame.fills)."""
        from engine.ecs.frame import fills

        return fills(self.scene, self.options.polygon)

    def select(self, entity: int | None) -> None:
        """Select an entity (from a pick or the panel's list); None clears the selection."""
        self.selected = entity
        self.picked = self.scene.name_of.get(entity, "") if entity is not None else ""

    # one method per toggle key (keys.TOGGLE_KEYS), also called by the panel
    def toggle_fill(self):
        self.options.polygon = "line" if self.filled() else "fill"

    toggle_cull = _flips("cull_back")
    toggle_axes = _flips("axes")
    toggle_curves = _flips("curves")
    toggle_bounds = _flips("bounds")
    toggle_normals = _flips("normals")
    toggle_lod = _flips("lod")

    def next_shading(self):
        self.options.shading = _next(SHADING_MODES, self.options.shading)

    def next_texture_filter(self):
        self.options.texture_filter = _next(TEXTURE_FILTERS, self.options.texture_filter)

    def toggle_pause(self):
        self.paused = not self.paused

    def slower(self):
        self.scale_index = max(0, self.scale_index - 1)

    def faster(self):
        self.scale_index = min(len(TIME_SCALES) - 1, self.scale_index + 1)

    def toggle_hud(self):
        self.show_hud = not self.show_hud

    def toggle_help(self):
        self.show_help = not self.show_help

    def status_lines(self, fps: float, backend: str) -> list[str]:
        """The text HUD's lines (the panel shows the same facts as widgets)."""
        s = self.scene
        lines = [f"FPS {fps:.0f}   {s.drawn_models}/{s.total_models} entities drawn",
                 f"{backend} backend   t = {self.t:.1f} s x{self.time_scale:g}"
                 f"{'  (paused)' if self.paused else ''}"]
        o, default = self.options, RenderOptions()
        if (o.shading, o.texture_filter) != (default.shading, default.texture_filter):
            lines.append(f"{o.shading} shading, {o.texture_filter} textures")
        if self.picked:
            lines.append(f"selected: {self.picked}")
        return lines
