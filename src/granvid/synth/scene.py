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

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from granvid.errors import ParameterError
from granvid.synth.render import _background, _smooth_noise, _sprite, render
from granvid.synth.scenarios import _MODIFIERS, SCENARIOS, ObjectSpec, _Builder, _Config
from granvid.synth.truth import EVENT_TYPES, ground_truth
from granvid.synth.writer import write_scene

__all__ = ["ObjectSpec", "Scene", "make_scene", "SCENARIOS", "EVENT_TYPES"]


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
        self.records, self.events = ground_truth(self)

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

    def render(self, t: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB uint8, depth uint8 and uint16 instance mask of frame ``t``
        (:func:`granvid.synth.render.render`)."""
        return render(self, t)

    def write(self, out: str | os.PathLike[str], *, progress: bool = False) -> Path:
        """Write the scene in the layout of the module docstring; returns the folder
        (:func:`granvid.synth.writer.write_scene`)."""
        return write_scene(self, out, progress=progress)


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
