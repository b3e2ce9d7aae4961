"""Animations are encoded while they are drawn (engine.render.stream): the same bytes as
handing Pillow every frame at once, each frame taken only when the encoder wants it, and a
frame that fails to draw fails the render as itself, leaving no file."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from engine.ecs.scene import load_scene
from engine.render import offscreen
from engine.render.offscreen import render_animation
from engine.render.stream import FrameStream


def _frames(count: int = 9) -> list[np.ndarray]:
    rng = np.random.default_rng(3)
    frames = [np.clip(rng.normal(110, 40, (30, 40, 3)) + 9 * i, 0, 255).astype(np.uint8)
              for i in range(count)]
    if count > 5:  # a repeated frame: the GIF writer merges it into the one before
        frames[5] = frames[4].copy()
    return frames


def _save(first: Image.Image, rest: list, fmt: str) -> bytes:
    out = io.BytesIO()
    first.save(out, format=fmt, save_all=True, append_images=rest, duration=40, loop=0)
    return out.getvalue()


@pytest.mark.parametrize("fmt", ["GIF", "WEBP"])
def test_a_stream_writes_the_bytes_of_a_list(fmt):
    frames = _frames()
    images = [Image.fromarray(f, "RGB") for f in frames]
    stream = FrameStream(iter(frames[1:]), len(frames) - 1, images[0])
    assert _save(images[0], [stream], fmt) == _save(images[0], images[1:], fmt)
    assert stream.tell() == len(frames) - 2


@pytest.mark.parametrize("fmt", ["GIF", "WEBP"])
def test_each_frame_is_drawn_only_once_the_encoder_took_the_one_before(fmt):
    frames = _frames()
    seen = []

    def drawn():
        for i, frame in enumerate(frames[1:]):
            seen.append(stream.tell())  # where the encoder is when frame i is drawn
            yield frame

    first = Image.fromarray(frames[0], "RGB")
    stream = FrameStream(drawn(), len(frames) - 1, first)
    _save(first, [stream], fmt)
    assert seen == list(range(-1, len(frames) - 2))


def test_a_stream_only_goes_forward_and_ends_where_it_said():
    frames = _frames(4)
    first = Image.fromarray(frames[0], "RGB")
    stream = FrameStream(iter(frames[1:]), 3, first)
    stream.seek(0)
    with pytest.raises(ValueError, match="forward"):
        stream.seek(2)
    with pytest.raises(EOFError):
        stream.seek(3)
    short = FrameStream(iter(frames[1:2]), 3, first)
    short.seek(0)
    with pytest.raises(ValueError, match="ended after 1 of 3"):
        short.seek(1)


@pytest.mark.parametrize("name", ["a.webp", "a.gif"])
def test_a_frame_that_fails_fails_the_render_as_itself_and_leaves_nothing(examples, tmp_path,
                                                                         monkeypatch, name):
    scene = load_scene(examples / "animation.xml")
    drawn = []
    real = offscreen.render

    def failing(scene, t, *args):
        drawn.append(t)
        if len(drawn) == 4:  # a read error while drawing: not "cannot write a.webp"
            raise PermissionError(13, "Permission denied", "texture.png")
        return real(scene, t, *args)

    monkeypatch.setattr(offscreen, "render", failing)
    with pytest.raises(PermissionError, match="texture.png"):
        render_animation(scene, tmp_path / name, 8, 10.0, size=(32, 24), backend="soft")
    assert len(drawn) == 4 and list(tmp_path.iterdir()) == []


def test_render_animation_encodes_each_frame_before_the_next_is_drawn(examples, tmp_path,
                                                                     monkeypatch):
    scene = load_scene(examples / "animation.xml")
    events = []
    real_render, real_seek = offscreen.render, FrameStream.seek

    def render(scene, t, *args):
        events.append("draw")
        return real_render(scene, t, *args)

    def seek(self, frame):
        real_seek(self, frame)
        events.append("encode")

    monkeypatch.setattr(offscreen, "render", render)
    monkeypatch.setattr(FrameStream, "seek", seek)
    render_animation(scene, tmp_path / "a.webp", 5, 10.0, size=(32, 24), backend="soft")
    # the first frame is drawn before the output is opened, then each is encoded as drawn
    assert events == ["draw"] + ["draw", "encode"] * 4
    assert Image.open(tmp_path / "a.webp").n_frames == 5
