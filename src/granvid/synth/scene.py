"""Synthetic scenes: textured objects on a textured static background, exact ground truth.

Each scene is fully determined by its scenario, size, frame count, fps and seed. Objects move
with piecewise-constant velocities (so stops, starts and direction changes happen at exact
frames and become labelled events), are drawn far to near, and a foreground pillar (the nearest
thing in the scene) can hide them completely. Ground truth per frame and object: amodal box
(the whole shape, even where hidden or outside the frame), visible box (bounding box of the
visible pixels), visibility (visible / all shape pixels), occluded flag (some in-frame part is
hidden by something nearer), motion state (``moving`` / ``stopped`` / ``random``) and an
instance-id mask of the visible pixels.

Scenarios (combine with ``+``, e.g. ``occlusion+noise``):

``single``        one person crossing the scene
``multi``         several people and cars, different speeds and directions
``appear``        objects entering after the start
``stop-go``       moving → stopped → moving
``sudden-change`` an abrupt stop and an abrupt direction reversal (book ch. 7 events)
``overlap``       two objects cross at different depths (partial occlusion)
``occlusion``     a person passes fully behind a foreground pillar and re-emerges
``illumination``  gradual global brightness change (gain 0.75 → 1.25)
``noise``         Gaussian sensor noise (σ = 10 gray levels)
``random-motion`` jittering distractors (the book's "noise" movers) beside one walker
``pan``           the camera pans and zooms slowly: the view is a window of the scene that
                  moves 0.2 of the width across it while zooming 1.3× → 1.4× (ground truth in
                  the view's pixels; an object in the scene but outside the view has
                  visibility 0)

On-disk layout written by :meth:`Scene.write` (readable by :func:`granvid.io.open_source`,
:func:`granvid.io.groundtruth.read_mot`, :class:`~granvid.io.groundtruth.CDnetGroundTruth` and
:func:`~granvid.io.groundtruth.read_synth`)::

    OUT/img1/%06d.png          RGB frames (lossless)
    OUT/depth/%06d.png         depth, uint8 (Kinect: nearer = smaller; IR: nearer = brighter)
    OUT/instances/%06d.png     uint16 instance ids of visible pixels (0 = background)
    OUT/groundtruth/gt%06d.png CDnet-style masks (255 object, 0 background)
    OUT/temporalROI.txt        "1 N" (every frame is evaluated)
    OUT/gt/gt.txt              MOTChallenge: frame,id,x,y,w,h,consider,class,visibility
                               (amodal boxes, 1-based pixels as in MOTChallenge; jittering
                               distractors have consider = 0: they are noise, not objects)
    OUT/gt/gt_visible.txt      the same with visible boxes (frames where something shows)
    OUT/gt.json                meta, objects, per-frame records, events (0-based frames/pixels)
    OUT/seqinfo.ini            MOTChallenge sequence info (frame rate, size, length)
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from granvid.errors import ParameterError

__all__ = ["ObjectSpec", "Scene", "make_scene", "SCENARIOS", "EVENT_TYPES"]

#: Event types and whether each is a "sudden change" (book ch. 7).
EVENT_TYPES: dict[str, bool] = {
    "appear": False,
    "exit": False,
    "stop": True,
    "start": True,
    "direction-change": True,
    "speed-change": False,
    "occlusion-start": False,
    "occlusion-end": False,
}
_MOT_CLASS = {"person": 1, "car": 3, "distractor": 12}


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
def _smooth_noise(rng: np.random.Generator, h: int, w: int, scale: float) -> np.ndarray:
    """Zero-mean, unit-range band-limited noise."""
    small = rng.standard_normal((max(2, int(h / scale) + 2), max(2, int(w / scale) + 2)))
    big = cv2.resize(small.astype(np.float32), (w, h), interpolation=cv2.INTER_CUBIC)
    big -= big.mean()
    return big / (np.abs(big).max() + 1e-9)


def _background(rng: np.random.Generator, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """Textured static background (RGB float32) and its depth (0 near … 1 far)."""
    yy = np.linspace(0.0, 1.0, h, dtype=np.float32)[:, None]
    base = np.empty((h, w, 3), np.float32)
    sky = np.array([150, 170, 190], np.float32)
    ground = np.array([110, 115, 95], np.float32)
    horizon = 0.3
    t = np.clip((yy - horizon) * 8 + 0.5, 0, 1)[..., None]
    base[:] = sky * (1 - t) + ground * t
    for scale, amp in ((40.0, 28.0), (9.0, 14.0), (2.5, 8.0)):
        n = np.stack([_smooth_noise(rng, h, w, scale) for _ in range(3)], axis=-1)
        base += amp * (0.6 * n + 0.4 * n.mean(axis=-1, keepdims=True))
    # Building blocks / windows on the upper part, paving stripes on the ground.
    for _ in range(6):
        x0 = int(rng.integers(0, w))
        bw = int(rng.integers(w // 12, w // 5))
        top = int(rng.integers(0, int(horizon * h)))
        col = rng.uniform(70, 200, 3).astype(np.float32)
        base[top : int(horizon * h) + 2, x0 : x0 + bw] = (
            0.5 * base[top : int(horizon * h) + 2, x0 : x0 + bw] + 0.5 * col
        )
    stripe = (np.sin(np.arange(w, dtype=np.float32) / max(w, 1) * 40.0) > 0.6)[None, :]
    base[int(horizon * h) :] += 10.0 * stripe[..., None] * (yy[int(horizon * h) :, :, None] > 0)
    depth = np.broadcast_to(
        1.0 - 0.5 * np.clip((yy - horizon) / (1 - horizon), 0, 1), (h, w)
    ).astype(np.float32)
    depth = np.where(yy < horizon, 1.0, depth).astype(np.float32)
    return base, depth


def _sprite(rng: np.random.Generator, kind: str, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """Textured RGB float32 sprite and its boolean shape mask."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    tex = np.stack([_smooth_noise(rng, h, w, 3.0) for _ in range(3)], axis=-1) * 25.0
    img = np.empty((h, w, 3), np.float32)
    if kind == "person":
        head_r = max(1.5, 0.22 * w + 0.02 * h)
        cy_head = head_r + 0.5
        head = (xx - w / 2 + 0.5) ** 2 + (yy - cy_head) ** 2 <= head_r**2
        torso_top, torso_bot = 2 * head_r, 0.62 * h
        torso = (
            ((xx - w / 2 + 0.5) / (w / 2)) ** 2
            + ((yy - (torso_top + torso_bot) / 2) / ((torso_bot - torso_top) / 2 + 1e-6)) ** 2
        ) <= 1.0
        legs = (yy >= 0.55 * h) & (np.abs(np.abs(xx - w / 2 + 0.5) - 0.2 * w) <= 0.16 * w + 0.5)
        mask = head | torso | legs
        shirt = rng.uniform(40, 230, 3)
        pants = rng.uniform(20, 120, 3)
        skin = np.array([220, 170, 140]) + rng.uniform(-30, 20, 3)
        img[:] = shirt
        img[yy >= 0.55 * h] = pants
        img[head] = skin
    elif kind == "car":
        r = 0.2 * h
        inside = np.ones((h, w), bool)
        for cx, cy in ((r, r), (w - 1 - r, r)):
            corner = ((xx < r) if cx == r else (xx > w - 1 - r)) & (yy < r)
            inside &= ~corner | ((xx - cx) ** 2 + (yy - cy) ** 2 <= r**2)
        mask = inside & (yy >= 0)
        body = rng.uniform(30, 230, 3)
        img[:] = body
        win = (yy > 0.12 * h) & (yy < 0.45 * h) & (xx > 0.2 * w) & (xx < 0.8 * w)
        img[win] = np.array([60, 80, 100]) + rng.uniform(-10, 10, 3)
        wr = 0.16 * h
        for cx in (0.22 * w, 0.78 * w):
            wheel = (xx - cx) ** 2 + (yy - (h - 1 - wr)) ** 2 <= wr**2
            img[wheel] = 25
    else:  # distractor: a leafy blob
        mask = ((xx - w / 2 + 0.5) ** 2 + (yy - h / 2 + 0.5) ** 2) <= (min(w, h) / 2) ** 2
        img[:] = np.array([60, 140, 60]) + rng.uniform(-30, 30, 3)
    img += tex
    return img, mask


class Scene:
    """A rendered synthetic scene; see the module docstring.

    Iterating yields ``(rgb, depth, instances, records)`` per frame: the RGB uint8 image, the
    depth uint8 map, the uint16 instance mask and the list of per-object ground-truth dicts.
    """

    def __init__(self, scenario: str, cfg: _Config, objects: list[ObjectSpec]) -> None:
        self.scenario, self.cfg, self.objects = scenario, cfg, objects
        rng = np.random.default_rng(cfg.seed)
        self._bg, self._bg_depth = _background(rng, cfg.width, cfg.height)
        self._pillar_img: np.ndarray | None = None
        if cfg.pillar is not None:
            px, pw = cfg.pillar
            tex = np.stack([_smooth_noise(rng, cfg.height, pw, 4.0) for _ in range(3)], -1)
            shade = (
                0.75 + 0.25 * np.cos(np.linspace(-1.2, 1.2, pw, dtype=np.float32))[None, :, None]
            )
            self._pillar_img = (np.array([170, 150, 120], np.float32) + 25 * tex) * shade
        self._sprites = {o.id: _sprite(rng, o.kind, *o.size) for o in objects}
        self._noise_seed = int(rng.integers(0, 2**31 - 1))
        self._paths = {o.id: self._trajectory(o, rng) for o in objects}
        self.records, self.events = self._ground_truth()

    # -- geometry --------------------------------------------------------------------------------
    def view(self, t: int) -> np.ndarray:
        """The camera at frame ``t``: the 2 × 3 affine from scene pixels to the frame's pixels
        (the identity but for ``pan``: zoom ``z`` 1.3 → 1.4 about a centre that moves from
        −0.1 to +0.1 of the width, so the view stays inside the scene)."""
        cfg = self.cfg
        if not cfg.pan:
            return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        u = t / max(cfg.frames - 1, 1)
        z = 1.3 + 0.1 * u
        cx = cfg.width * (0.5 + 0.2 * (u - 0.5))
        cy = cfg.height * 0.5
        return np.array(
            [[z, 0.0, cfg.width / 2 - z * cx], [0.0, z, cfg.height / 2 - z * cy]], np.float64
        )

    def _to_view(self, t: int, img: np.ndarray, nearest: bool) -> np.ndarray:
        if not self.cfg.pan:
            return img
        flags = cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR
        return cv2.warpAffine(img, self.view(t), (self.cfg.width, self.cfg.height), flags=flags)

    def _trajectory(self, o: ObjectSpec, rng: np.random.Generator) -> np.ndarray:
        """Top-left ``(x, y)`` per frame (NaN before the object starts)."""
        n = self.cfg.frames
        out = np.full((n, 2), np.nan)
        if o.start >= n:
            return out
        if o.jitter > 0:
            steps = rng.integers(-o.jitter, o.jitter + 1, size=(n - o.start, 2))
            steps[0] = 0
            out[o.start :] = np.asarray(o.pos) + steps
            return out
        vel = np.zeros((n - o.start, 2))
        k = 1  # velocity applies from the second frame on
        for length, vx, vy in o.segments:
            vel[k : k + length] = (vx, vy)
            k += length
            if k >= vel.shape[0]:
                break
        out[o.start :] = np.asarray(o.pos, dtype=np.float64) + np.cumsum(vel, axis=0)
        return out

    def _ground_truth(self) -> tuple[list[list[dict[str, Any]]], list[dict[str, Any]]]:
        cfg = self.cfg
        records: list[list[dict[str, Any]]] = []
        events: list[dict[str, Any]] = []
        seen: set[int] = set()
        hidden: dict[int, bool] = {}
        prev_vel: dict[int, np.ndarray] = {}
        in_frame_prev: dict[int, bool] = {}
        for t in range(cfg.frames):
            world = self._render_instances(t)
            inst = self._to_view(t, world, nearest=True)
            m = self.view(t)  # scene -> frame pixels (the identity but for pan)
            zoom = m[0, 0]
            ids, counts = np.unique(inst, return_counts=True)
            vis_count = dict(zip(ids.tolist(), counts.tolist()))
            if cfg.pan:  # hidden by something nearer is a matter of the scene, not the view
                ids, counts = np.unique(world, return_counts=True)
            world_count = dict(zip(ids.tolist(), counts.tolist()))
            recs = []
            for o in self.objects:
                pos = self._paths[o.id][t]
                if np.isnan(pos[0]):
                    continue
                w, h = o.size
                x, y = float(np.round(pos[0])), float(np.round(pos[1]))
                inside = self._in_frame_pixels(o, x, y)
                total = int(self._sprites[o.id][1].sum())
                if inside == 0:
                    if in_frame_prev.get(o.id):
                        events.append({"frame": t, "object_id": o.id, "type": "exit"})
                    in_frame_prev[o.id] = False
                    continue
                if o.id not in seen:
                    seen.add(o.id)
                    events.append({"frame": t, "object_id": o.id, "type": "appear"})
                in_frame_prev[o.id] = True
                nvis = vis_count.get(o.id, 0)
                visible = None
                if nvis:
                    ys, xs = np.nonzero(inst == o.id)
                    visible = [
                        float(xs.min()),
                        float(ys.min()),
                        float(xs.max() - xs.min() + 1),
                        float(ys.max() - ys.min() + 1),
                    ]
                if o.jitter > 0:
                    state = "random"
                else:
                    step = (
                        self._paths[o.id][t] - self._paths[o.id][t - 1]
                        if t > o.start
                        else np.zeros(2)
                    )
                    vel = np.asarray(self._segment_velocity(o, t - o.start))
                    state = "moving" if np.any(np.abs(vel) > 1e-9) else "stopped"
                    del step
                    if o.id in prev_vel:
                        ev = _velocity_event(prev_vel[o.id], vel)
                        if ev:
                            events.append({"frame": t, "object_id": o.id, "type": ev})
                    prev_vel[o.id] = vel
                fully = nvis == 0
                if fully != hidden.get(o.id, False):
                    events.append(
                        {
                            "frame": t,
                            "object_id": o.id,
                            "type": "occlusion-start" if fully else "occlusion-end",
                        }
                    )
                    hidden[o.id] = fully
                recs.append(
                    {
                        "id": o.id,
                        "kind": o.kind,
                        "amodal": [
                            float(m[0, 0] * x + m[0, 2]),
                            float(m[1, 1] * y + m[1, 2]),
                            float(m[0, 0] * w),
                            float(m[1, 1] * h),
                        ],
                        "visible": visible,
                        "visibility": round(min(1.0, nvis / (total * zoom**2)), 6),
                        "occluded": bool(world_count.get(o.id, 0) < inside),
                        "state": state,
                        "depth": o.depth,
                    }
                )
            records.append(recs)
        for e in events:
            e["sudden"] = EVENT_TYPES[e["type"]]
            e["timestamp"] = round(e["frame"] / cfg.fps, 6)
        return records, events

    def _segment_velocity(self, o: ObjectSpec, k: int) -> tuple[float, float]:
        """Velocity that moved the object into its local frame ``k`` (0 at its first frame)."""
        if k <= 0:
            seg = o.segments[0]
            return seg[1], seg[2]
        acc = 1
        for length, vx, vy in o.segments:
            if k < acc + length:
                return vx, vy
            acc += length
        return o.segments[-1][1], o.segments[-1][2]

    def _in_frame_pixels(self, o: ObjectSpec, x: float, y: float) -> int:
        _, mask = self._sprites[o.id]
        sl = self._placement(o, x, y)
        if sl is None:
            return 0
        (fy, fx), (sy, sx) = sl
        return int(mask[sy, sx].sum())

    def _placement(self, o: ObjectSpec, x: float, y: float):
        W, H = self.cfg.width, self.cfg.height
        w, h = o.size
        xi, yi = int(x), int(y)
        x0, y0, x1, y1 = max(xi, 0), max(yi, 0), min(xi + w, W), min(yi + h, H)
        if x1 <= x0 or y1 <= y0:
            return None
        return ((slice(y0, y1), slice(x0, x1)), (slice(y0 - yi, y1 - yi), slice(x0 - xi, x1 - xi)))

    def _order(self) -> list[ObjectSpec]:
        return sorted(self.objects, key=lambda o: -o.depth)

    def _placed(self, t: int):
        """Objects drawn at frame ``t``, far to near: ``(object, frame slices, sprite slices,
        shape mask)``."""
        for o in self._order():
            pos = self._paths[o.id][t]
            if np.isnan(pos[0]):
                continue
            sl = self._placement(o, float(np.round(pos[0])), float(np.round(pos[1])))
            if sl is None:
                continue
            (fy, fx), (sy, sx) = sl
            yield o, (fy, fx), (sy, sx), self._sprites[o.id][1][sy, sx]

    def _render_instances(self, t: int) -> np.ndarray:
        inst = np.zeros((self.cfg.height, self.cfg.width), np.uint16)
        for o, (fy, fx), _, m in self._placed(t):
            inst[fy, fx][m] = o.id
        if self.cfg.pillar is not None:
            px, pw = self.cfg.pillar
            inst[:, max(px, 0) : px + pw] = 0
        return inst

    # -- rendering -------------------------------------------------------------------------------
    def render(self, t: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB uint8, depth uint8 and uint16 instance mask of frame ``t``."""
        cfg = self.cfg
        if not 0 <= t < cfg.frames:
            raise ParameterError(f"frame {t} is outside the scene (0..{cfg.frames - 1})")
        img = self._bg.copy()
        depth = self._bg_depth.copy()
        inst = np.zeros((cfg.height, cfg.width), np.uint16)
        for o, (fy, fx), (sy, sx), m in self._placed(t):
            spr = self._sprites[o.id][0]
            img[fy, fx][m] = spr[sy, sx][m]
            depth[fy, fx][m] = 0.1 + 0.8 * o.depth
            inst[fy, fx][m] = o.id
        if self._pillar_img is not None and cfg.pillar is not None:
            px, pw = cfg.pillar
            x0, x1 = max(px, 0), min(px + pw, cfg.width)
            img[:, x0:x1] = self._pillar_img[:, x0 - px : x1 - px]
            depth[:, x0:x1] = 0.05
            inst[:, x0:x1] = 0
        if cfg.pan:
            img = self._to_view(t, img, nearest=False)
            depth = self._to_view(t, depth, nearest=False)
            inst = self._to_view(t, inst, nearest=True)
        g0, g1 = cfg.gain
        gain = g0 + (g1 - g0) * (t / max(cfg.frames - 1, 1))
        img *= gain
        if cfg.noise > 0:
            rng = np.random.default_rng([self._noise_seed, t])
            img += rng.normal(0.0, cfg.noise, img.shape).astype(np.float32)
        rgb = np.clip(np.rint(img), 0, 255).astype(np.uint8)
        d8 = np.clip(np.rint(depth * 255.0), 0, 255).astype(np.uint8)
        if cfg.depth_mode == "ir":
            d8 = 255 - d8
        return rgb, d8, inst

    def __len__(self) -> int:
        return self.cfg.frames

    def __iter__(self) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]]:
        for t in range(self.cfg.frames):
            rgb, d, inst = self.render(t)
            yield rgb, d, inst, self.records[t]

    @property
    def sudden_events(self) -> list[dict[str, Any]]:
        """The labelled sudden-change events (stop, start, direction change)."""
        return [e for e in self.events if e["sudden"]]

    def meta(self) -> dict[str, Any]:
        c = self.cfg
        return {
            "scenario": self.scenario,
            "width": c.width,
            "height": c.height,
            "frames": c.frames,
            "fps": c.fps,
            "seed": c.seed,
            "noise": c.noise,
            "gain": list(c.gain),
            "pillar": list(c.pillar) if c.pillar else None,
            "depth_mode": c.depth_mode,
            "conventions": "0-based frames and pixels; boxes [x, y, w, h], top-left origin",
        }

    # -- writing ---------------------------------------------------------------------------------
    def write(self, out: str | os.PathLike[str], *, progress: bool = False) -> Path:
        """Write the scene in the layout of the module docstring; returns the folder."""
        from granvid.io.writers import MaskWriter

        root = Path(out)
        root.mkdir(parents=True, exist_ok=True)
        frames_w = MaskWriter(root / "img1")
        depth_w = MaskWriter(root / "depth")
        inst_w = MaskWriter(root / "instances")
        cd_w = MaskWriter(root / "groundtruth", prefix="gt")
        it: Any = range(self.cfg.frames)
        if progress:
            from tqdm import tqdm

            it = tqdm(it, desc="synth", unit="frame")
        for t in it:
            rgb, d, inst = self.render(t)
            p = frames_w.path_for(t + 1)
            cv2.imwrite(str(p), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
            depth_w.write(t + 1, d)
            inst_w.write(t + 1, inst.astype(np.uint16))
            cd_w.write(t + 1, (inst > 0).astype(np.uint8) * 255)
        (root / "temporalROI.txt").write_text(f"1 {self.cfg.frames}\n")
        (root / "gt").mkdir(exist_ok=True)
        with (
            open(root / "gt" / "gt.txt", "w") as fa,
            open(root / "gt" / "gt_visible.txt", "w") as fv,
        ):
            for t, recs in enumerate(self.records):
                for r in recs:
                    cls = _MOT_CLASS[r["kind"]]
                    x, y, w, h = r["amodal"]
                    consider = 0 if r["kind"] == "distractor" else 1  # MOT "consider" flag
                    fa.write(
                        f"{t + 1},{r['id']},{x + 1:g},{y + 1:g},{w:g},{h:g},{consider},{cls},"
                        f"{r['visibility']:.4f}\n"
                    )
                    if r["visible"] is not None:
                        x, y, w, h = r["visible"]
                        fv.write(
                            f"{t + 1},{r['id']},{x + 1:g},{y + 1:g},{w:g},{h:g},{consider},"
                            f"{cls},{r['visibility']:.4f}\n"
                        )
        (root / "seqinfo.ini").write_text(
            "[Sequence]\n"
            f"name={root.name}\nimDir=img1\nframeRate={self.cfg.fps:g}\n"
            f"seqLength={self.cfg.frames}\nimWidth={self.cfg.width}\n"
            f"imHeight={self.cfg.height}\nimExt=.png\n"
        )
        payload = {
            "meta": self.meta(),
            "objects": [
                asdict(o) | {"segments": [list(s) for s in o.segments]} for o in self.objects
            ],
            "frames": self.records,
            "events": self.events,
        }
        (root / "gt.json").write_text(json.dumps(payload, separators=(",", ":")) + "\n")
        return root


def _velocity_event(v0: np.ndarray, v1: np.ndarray) -> str | None:
    """Event type at a velocity change (None when the velocity is unchanged)."""
    s0, s1 = float(np.hypot(*v0)), float(np.hypot(*v1))
    if np.allclose(v0, v1):
        return None
    if s0 > 1e-9 and s1 <= 1e-9:
        return "stop"
    if s0 <= 1e-9 and s1 > 1e-9:
        return "start"
    cosang = float(np.dot(v0, v1)) / (s0 * s1)
    if cosang < math.cos(math.radians(45)):
        return "direction-change"
    return "speed-change"


def make_scene(
    scenario: str = "single",
    *,
    frames: int = 150,
    size: tuple[int, int] = (320, 240),
    fps: float = 15.0,
    seed: int = 0,
    noise: float | None = None,
    depth_mode: str = "kinect",
) -> Scene:
    """Build a synthetic scene.

    Parameters
    ----------
    scenario : str
        One of :data:`SCENARIOS`, or several joined with ``+`` (``"occlusion+noise"``).
    frames : int
        Number of frames (>= 1).
    size : (int, int)
        ``(width, height)``, each >= 16.
    fps : float
        Frame rate (> 0), used for timestamps.
    seed : int
        Everything (background, textures, jitter, noise) follows from it.
    noise : float, optional
        Sensor noise σ in gray levels (overrides the ``noise`` scenario's 10).
    depth_mode : {"kinect", "ir"}
        Kinect: nearer = smaller depth value; IR: nearer = brighter.
    """
    names = [s.strip() for s in str(scenario).split("+") if s.strip()]
    if not names:
        raise ParameterError("scenario must name at least one of: " + ", ".join(SCENARIOS))
    bad = [n for n in names if n not in SCENARIOS]
    if bad:
        raise ParameterError(f"unknown scenario {bad[0]!r}; choose from: " + ", ".join(SCENARIOS))
    w, h = (int(v) for v in size)
    if w < 16 or h < 16:
        raise ParameterError(f"size must be at least 16x16 pixels, got {w}x{h}")
    if int(frames) < 1:
        raise ParameterError(f"frames must be >= 1, got {frames}")
    if not fps > 0:
        raise ParameterError(f"fps must be > 0, got {fps}")
    if noise is not None and noise < 0:
        raise ParameterError(f"noise must be >= 0, got {noise}")
    if depth_mode not in ("kinect", "ir"):
        raise ParameterError(f"depth_mode must be 'kinect' or 'ir', got {depth_mode!r}")
    cfg = _Config(w, h, int(frames), float(fps), int(seed), depth_mode=depth_mode)
    b = _Builder(cfg, np.random.default_rng([int(seed), 1]))
    ordered = [n for n in names if n not in _MODIFIERS] + [n for n in names if n in _MODIFIERS]
    for n in dict.fromkeys(ordered):
        SCENARIOS[n](b)
    if noise is not None:
        cfg.noise = float(noise)
    return Scene("+".join(names), cfg, b.objects)
