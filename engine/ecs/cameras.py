"""Camera controllers: the original's orbital, free and third-person cameras, with smooth motion.

Each controller turns held keys and mouse motion into motion of a ``Camera`` component
(SEED_FEATURES.md section 4.3 for the keys and speeds).  The original moved at full speed the
instant a key went down and stopped dead when it came up; here every motion channel eases towards
its target speed with a time constant ``SMOOTHING`` (0.12 s) and is integrated in closed form,

    v(t) = target + (v0 - target) e^(-t/tau)
    x(t) = x0 + target t + (v0 - target) tau (1 - e^(-t/tau)),

so holding a key for a second moves the camera by the same amount at 30 or 240 frames a second
(frame-rate independence is exact, not approximate).

Inputs are plain data (``Inputs``), so controllers are tested without a window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from engine.ecs.components import Camera

SMOOTHING = 0.12          # seconds: time constant of the ease in and out
ORBIT_SPEED = 2.5         # rad/s (arrows, orbital and third-person)
ZOOM_SPEED = 0.8          # radius shrinks as e^(-0.8 t) while zooming in
LOOK_SPEED = 1.5          # rad/s (arrows, free camera)
FREE_SPEED = 100.0        # units/s (WASD, free camera; the original's)
MOUSE_RADIANS = 0.005     # per pixel dragged
WHEEL_ZOOM = 0.1          # log-radius per wheel step
POLAR_LIMIT = 0.01        # keeps the orbit off the poles, as the original
PITCH_LIMIT = math.pi / 2 - 0.01


@dataclass
class Inputs:
    """What the user does this frame: held key names ('up', 'down', 'left', 'right', 'w',
    'a', 's', 'd', 'space', 'shift', 'zoom_in', 'zoom_out'), mouse drag in pixels, wheel steps."""

    held: set = field(default_factory=set)
    drag: tuple = (0.0, 0.0)
    wheel: float = 0.0


class _Channel:
    """One smoothed motion: velocity easing towards a target, integrated exactly."""

    __slots__ = ("velocity",)

    def __init__(self):
        self.velocity = 0.0

    def advance(self, target: float, dt: float) -> float:
        """The distance moved during dt (and the new velocity kept)."""
        if dt <= 0:
            return 0.0
        decay = math.exp(-dt / SMOOTHING)
        moved = target * dt + (self.velocity - target) * SMOOTHING * (1.0 - decay)
        self.velocity = target + (self.velocity - target) * decay
        return moved


def _axis(held: set, positive: str, negative: str) -> float:
    return float(positive in held) - float(negative in held)


class OrbitalController:
    """Orbit around ``look_at``: arrows (or a drag) change azimuth and polar angle, the zoom keys
    (or the wheel) the radius.  The pole is world +Y, as in the original."""

    def __init__(self, camera: Camera):
        self.camera = camera
        self._azimuth, self._polar, self._zoom = _Channel(), _Channel(), _Channel()
        self.sync_from_camera()

    def sync_from_camera(self) -> None:
        """Take the orbit from the camera as it is now (after something else moved it)."""
        d = np.asarray(self.camera.position, float) - np.asarray(self.camera.look_at, float)
        self.radius = max(float(np.linalg.norm(d)), 1e-6)
        self.azimuth = math.atan2(d[2], d[0])
        self.polar = math.acos(max(-1.0, min(1.0, d[1] / self.radius)))

    def update(self, dt: float, inputs: Inputs) -> None:
        held = inputs.held
        self.azimuth += self._azimuth.advance(ORBIT_SPEED * _axis(held, "left", "right"), dt)
        self.polar += self._polar.advance(ORBIT_SPEED * _axis(held, "down", "up"), dt)
        log_r = self._zoom.advance(ZOOM_SPEED * _axis(held, "zoom_out", "zoom_in"), dt)
        dx, dy = inputs.drag
        self.azimuth += dx * MOUSE_RADIANS
        self.polar -= dy * MOUSE_RADIANS
        self.radius *= math.exp(log_r - inputs.wheel * WHEEL_ZOOM)
        self.azimuth %= 2 * math.pi
        self.polar = min(max(self.polar, POLAR_LIMIT), math.pi - POLAR_LIMIT)
        self._apply()

    def _apply(self) -> None:
        s = math.sin(self.polar)
        offset = self.radius * np.array([s * math.cos(self.azimuth), math.cos(self.polar),
                                         s * math.sin(self.azimuth)])
        self.camera.position = np.asarray(self.camera.look_at, float) + offset


class FreeController:
    """Fly: arrows (or a drag) turn (yaw, pitch), W/S forward and back, A/D strafe, Space/Shift
    up and down along the camera's up vector."""

    def __init__(self, camera: Camera):
        self.camera = camera
        self._yaw, self._pitch = _Channel(), _Channel()
        self._move = [_Channel(), _Channel(), _Channel()]
        self.sync_from_camera()

    def sync_from_camera(self) -> None:
        """Take the heading from the camera as it is now (after something else moved it)."""
        d = np.asarray(self.camera.look_at, float) - np.asarray(self.camera.position, float)
        d /= max(np.linalg.norm(d), 1e-12)
        self.yaw = math.atan2(d[2], d[0])
        self.pitch = math.asin(max(-1.0, min(1.0, d[1])))

    def direction(self) -> np.ndarray:
        cp = math.cos(self.pitch)
        return np.array([cp * math.cos(self.yaw), math.sin(self.pitch), cp * math.sin(self.yaw)])

    def update(self, dt: float, inputs: Inputs) -> None:
        held = inputs.held
        self.yaw += self._yaw.advance(LOOK_SPEED * _axis(held, "right", "left"), dt)
        self.pitch += self._pitch.advance(LOOK_SPEED * _axis(held, "up", "down"), dt)
        dx, dy = inputs.drag
        self.yaw += dx * MOUSE_RADIANS
        self.pitch -= dy * MOUSE_RADIANS
        self.pitch = min(max(self.pitch, -PITCH_LIMIT), PITCH_LIMIT)
        d = self.direction()
        up = np.asarray(self.camera.up, float)
        right = np.cross(d, up)
        right /= max(np.linalg.norm(right), 1e-12)
        steps = [self._move[0].advance(FREE_SPEED * _axis(held, "d", "a"), dt),
                 self._move[1].advance(FREE_SPEED * _axis(held, "space", "shift"), dt),
                 self._move[2].advance(FREE_SPEED * _axis(held, "w", "s"), dt)]
        position = np.asarray(self.camera.position, float) + steps[0] * right + steps[1] * up \
            + steps[2] * d
        self.camera.position = position
        self.camera.look_at = position + d


class ThirdPersonController(OrbitalController):
    """An orbital camera around the player: W/S walk the player along the view's ground
    direction (W at 2 units/s, the others at 1, as the original), A/D strafe, Space/Shift
    vertical.  ``player_matrix()`` is the player's world transform: at the target, its +Z
    turned away from the camera."""

    WALK = {"w": 2.0, "s": 1.0, "a": 1.0, "d": 1.0, "space": 1.0, "shift": 1.0}

    def __init__(self, camera: Camera):
        super().__init__(camera)
        self._walk = [_Channel(), _Channel(), _Channel()]

    def update(self, dt: float, inputs: Inputs) -> None:
        held = inputs.held
        d = np.asarray(self.camera.look_at, float) - np.asarray(self.camera.position, float)
        front = np.array([d[0], 0.0, d[2]])
        front /= max(np.linalg.norm(front), 1e-12)
        up = np.array([0.0, 1.0, 0.0])
        right = np.cross(front, up)
        w = self.WALK
        target = [w["d"] * ("d" in held) - w["a"] * ("a" in held),
                  w["space"] * ("space" in held) - w["shift"] * ("shift" in held),
                  w["w"] * ("w" in held) - w["s"] * ("s" in held)]
        moved = [c.advance(t, dt) for c, t in zip(self._walk, target)]
        self.camera.look_at = (np.asarray(self.camera.look_at, float) + moved[0] * right
                               + moved[1] * up + moved[2] * front)
        super().update(dt, Inputs(held - set(self.WALK), inputs.drag, inputs.wheel))

    def player_matrix(self) -> np.ndarray:
        return player_placement(self.camera)


def player_placement(camera: Camera) -> np.ndarray:
    """translate(lookAt) rotate(atan2(d.x, d.z), Y): the player at the camera's target with its
    +Z facing away from the camera (d = lookAt - position)."""
    d = np.asarray(camera.look_at, float) - np.asarray(camera.position, float)
    angle = math.atan2(d[0], d[2])
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(4)
    m[0, 0], m[0, 2], m[2, 0], m[2, 2] = c, s, -s, c
    m[:3, 3] = camera.look_at
    return m


CONTROLLERS = {"orbital": OrbitalController, "free": FreeController,
               "thirdperson": ThirdPersonController}


def controller_for(camera: Camera):
    """The controller of the camera's ``kind``."""
    return CONTROLLERS.get(camera.kind, OrbitalController)(camera)
