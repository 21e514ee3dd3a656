"""The synthetic scenarios (:data:`SCENARIOS`): each adds objects with piecewise-constant
velocities (so stops, starts and turns happen at exact frames), or a modifier (illumination,
sensor noise, a panning camera), to a scene's configuration. :mod:`granvid.synth.scene`
lists them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ObjectSpec", "SCENARIOS"]


@dataclass
class ObjectSpec:
    """One moving object.

    ``segments`` are ``(frames, vx, vy)``: constant velocity (pixels per frame) for that many
    frames, the last segment lasting to the end. ``jitter > 0`` makes a distractor that hops by up
    to ``jitter`` pixels in x and y around its anchor every frame, instead of following segments.
    ``depth`` is the distance in [0, 1] (0 nearest); nearer objects are drawn over farther ones.
    """

    id: int
    kind: str
    size: tuple[int, int]
    pos: tuple[float, float]
    start: int = 0
    segments: list[tuple[int, float, float]] = field(default_factory=lambda: [(10**9, 0.0, 0.0)])
    depth: float = 0.5
    jitter: int = 0


@dataclass
class _Config:
    width: int
    height: int
    frames: int
    fps: float
    seed: int
    noise: float = 0.0
    gain: tuple[float, float] = (1.0, 1.0)
    pillar: tuple[int, int] | None = None  # (x, width)
    pan: bool = False
    depth_mode: str = "kinect"


class _Builder:
    """Shared state while composing scenarios: ids, vertical lanes, the global settings."""

    def __init__(self, cfg: _Config, rng: np.random.Generator) -> None:
        self.cfg, self.rng = cfg, rng
        self.objects: list[ObjectSpec] = []
        self._lane = 0

    @property
    def s(self) -> float:
        """Size unit: 1 at 240 pixels of height."""
        return self.cfg.height / 240.0

    def person(self) -> tuple[int, int]:
        return max(4, round(20 * self.s)), max(8, round(48 * self.s))

    def car(self) -> tuple[int, int]:
        return max(8, round(56 * self.s)), max(4, round(28 * self.s))

    def lane_y(self, h: int) -> float:
        """Top y for an object of height ``h`` in the next free horizontal lane."""
        lanes = (0.55, 0.25, 0.78, 0.40, 0.12, 0.66)
        frac = lanes[self._lane % len(lanes)]
        self._lane += 1
        return float(np.clip(frac * self.cfg.height - h / 2, 0, self.cfg.height - h))

    def crossing_speed(self, w: int, share: float = 0.8) -> float:
        """Speed that crosses the frame in ``share`` of the scene's frames."""
        return (self.cfg.width + w) / max(share * self.cfg.frames, 1.0)

    def add(
        self,
        kind: str,
        size: tuple[int, int],
        pos: tuple[float, float],
        *,
        segments: list[tuple[int, float, float]] | None = None,
        start: int = 0,
        depth: float = 0.5,
        jitter: int = 0,
    ) -> ObjectSpec:
        o = ObjectSpec(
            len(self.objects) + 1,
            kind,
            size,
            pos,
            start,
            segments or [(10**9, 0.0, 0.0)],
            depth,
            jitter,
        )
        self.objects.append(o)
        return o


def _single(b: _Builder) -> None:
    w, h = b.person()
    v = b.crossing_speed(w)
    b.add("person", (w, h), (-w * 0.5, b.lane_y(h)), segments=[(10**9, v, 0.0)], depth=0.5)


def _multi(b: _Builder) -> None:
    W = b.cfg.width
    pw, ph = b.person()
    cw, ch = b.car()
    b.add(
        "person",
        (pw, ph),
        (-pw * 0.5, b.lane_y(ph)),
        segments=[(10**9, b.crossing_speed(pw, 0.9), 0.0)],
        depth=0.45,
    )
    b.add(
        "car",
        (cw, ch),
        (W - cw * 0.5, b.lane_y(ch)),
        segments=[(10**9, -b.crossing_speed(cw, 0.5), 0.0)],
        depth=0.6,
    )
    y = b.lane_y(ph)
    b.add(
        "person",
        (pw, ph),
        (0.1 * W, y),
        segments=[(10**9, b.crossing_speed(pw, 1.6), -0.15 * b.s)],
        depth=0.35,
    )
    b.add(
        "car",
        (cw, ch),
        (-cw * 0.5, b.lane_y(ch)),
        segments=[(10**9, b.crossing_speed(cw, 0.7), 0.0)],
        depth=0.7,
    )


def _appear(b: _Builder) -> None:
    W, N = b.cfg.width, b.cfg.frames
    pw, ph = b.person()
    cw, ch = b.car()
    b.add(
        "person",
        (pw, ph),
        (0.1 * W, b.lane_y(ph)),
        segments=[(10**9, b.crossing_speed(pw, 1.5), 0.0)],
        depth=0.5,
    )
    b.add(
        "car",
        (cw, ch),
        (W, b.lane_y(ch)),
        start=N // 4,
        segments=[(10**9, -b.crossing_speed(cw, 0.5), 0.0)],
        depth=0.6,
    )
    b.add(
        "person",
        (pw, ph),
        (-pw, b.lane_y(ph)),
        start=N // 2,
        segments=[(10**9, b.crossing_speed(pw, 0.6), 0.0)],
        depth=0.4,
    )


def _stop_go(b: _Builder) -> None:
    N = b.cfg.frames
    pw, ph = b.person()
    v = b.crossing_speed(pw, 0.6)
    b.add(
        "person",
        (pw, ph),
        (-pw * 0.5, b.lane_y(ph)),
        segments=[(N // 3, v, 0.0), (N // 4, 0.0, 0.0), (10**9, v, 0.0)],
        depth=0.5,
    )


def _sudden_change(b: _Builder) -> None:
    W, N = b.cfg.width, b.cfg.frames
    pw, ph = b.person()
    cw, ch = b.car()
    v = b.crossing_speed(cw, 0.9)
    b.add(
        "car",
        (cw, ch),
        (-cw * 0.5, b.lane_y(ch)),
        segments=[(N // 3, v, 0.0), (10**9, 0.0, 0.0)],
        depth=0.6,
    )
    vp = b.crossing_speed(pw, 1.2)
    b.add(
        "person",
        (pw, ph),
        (0.15 * W, b.lane_y(ph)),
        segments=[(N // 2, vp, 0.0), (10**9, -vp, 0.0)],
        depth=0.4,
    )


def _overlap(b: _Builder) -> None:
    W = b.cfg.width
    pw, ph = b.person()
    y = b.lane_y(ph)
    v = b.crossing_speed(pw, 0.8)
    b.add(
        "person",
        (pw, ph),
        (0.5 * W - 0.4 * b.cfg.frames * v - pw / 2, y),
        segments=[(10**9, v, 0.0)],
        depth=0.3,
    )
    b.add(
        "person",
        (pw, ph),
        (0.5 * W + 0.4 * b.cfg.frames * v - pw / 2, y + 4 * b.s),
        segments=[(10**9, -v, 0.0)],
        depth=0.6,
    )


def _occlusion(b: _Builder) -> None:
    W = b.cfg.width
    pw, ph = b.person()
    pillar_w = max(pw + 4, round(1.8 * pw))
    b.cfg.pillar = (int(round(W / 2 - pillar_w / 2)), pillar_w)
    v = b.crossing_speed(pw, 0.8)
    b.add("person", (pw, ph), (-pw * 0.5, b.lane_y(ph)), segments=[(10**9, v, 0.0)], depth=0.5)


def _illumination(b: _Builder) -> None:
    b.cfg.gain = (0.75, 1.25)
    if not b.objects:
        _single(b)


def _noise(b: _Builder) -> None:
    b.cfg.noise = max(b.cfg.noise, 10.0)
    if not b.objects:
        _single(b)


def _pan(b: _Builder) -> None:
    b.cfg.pan = True
    if not b.objects:
        _single(b)


def _random_motion(b: _Builder) -> None:
    W, H = b.cfg.width, b.cfg.height
    d = max(4, round(14 * b.s))
    for fx, fy in ((0.2, 0.2), (0.75, 0.15), (0.55, 0.85)):
        b.add(
            "distractor",
            (d, d),
            (fx * W - d / 2, fy * H - d / 2),
            jitter=max(2, round(3 * b.s)),
            depth=0.8,
        )
    _single(b)


SCENARIOS: dict[str, Callable[[_Builder], None]] = {
    "single": _single,
    "multi": _multi,
    "appear": _appear,
    "stop-go": _stop_go,
    "sudden-change": _sudden_change,
    "overlap": _overlap,
    "occlusion": _occlusion,
    "illumination": _illumination,
    "noise": _noise,
    "random-motion": _random_motion,
    "pan": _pan,
}
# Modifiers run after the object-placing scenarios so they apply to the whole scene.
_MODIFIERS = ("illumination", "noise", "pan")


# ------------------------------------------------------------------------------------------------
