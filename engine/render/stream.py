"""Frames handed to Pillow's animated GIF/WebP writers while the rest are still being drawn.

Pillow's ``save(save_all=True, append_images=...)`` wants every frame before it starts, so an
animation used to be drawn whole, held in memory, then encoded on one core while the render
farm's workers sat idle (120 solar frames at 640x480: 1.5 s of WebP encoding after 12 s of
drawing).  Its writers read a multi-frame image one frame at a time, though -- ``seek(i)`` then
the pixels, as they read a GIF they re-encode -- so a FrameStream is such an image whose
``seek`` takes the next frame from the frame generator: the encoder works on frame i while the
workers draw i+1 and after, and (for WebP) holds encoded frames only.  The bytes written are
the ones writing the same frames as a list gives (tests/test_frame_stream.py).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from PIL import Image


class DrawFailed(Exception):
    """A frame could not be drawn: carries the drawing's own error through the writer (whose
    caller would otherwise read an OSError as a failed write)."""

    def __init__(self, error: BaseException):
        super().__init__(str(error))
        self.error = error


class FrameStream(Image.Image):
    """``count`` frames of ``frames`` (RGB (h, w, 3) uint8 arrays of one size), in order, as a
    multi-frame image that only seeks forward.  ``first`` is an image of that size (the frame
    before them, or any)."""

    def __init__(self, frames: Iterator[np.ndarray], count: int, first: Image.Image):
        super().__init__()
        self._frames = frames
        self._count = count
        self._index = -1
        self._mode = "RGB"
        self._size = first.size

    @property
    def n_frames(self) -> int:
        return self._count

    @property
    def is_animated(self) -> bool:
        return self._count > 1

    def tell(self) -> int:
        return self._index

    def seek(self, frame: int) -> None:
        if frame == self._index:
            return
        if frame >= self._count:
            raise EOFError("no more frames")
        if frame != self._index + 1:
            raise ValueError(f"a FrameStream seeks forward one frame at a time, not to {frame}")
        try:
            rgb = next(self._frames)
        except StopIteration:
            raise ValueError(f"the frames ended after {self._index + 1} of {self._count}") \
                from None
        except Exception as exc:  # noqa: BLE001 - carried to the caller as it was
            raise DrawFailed(exc) from exc
        image = Image.fromarray(np.ascontiguousarray(rgb), "RGB")
        if image.size != self._size:
            raise ValueError(f"frame {frame} is {image.size}, not {self._size}")
        self.im = image.im
        self._index = frame
