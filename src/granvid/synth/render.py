"""Rendering a synthetic scene: the textured background and sprites, and each frame's RGB,
depth and instance mask (drawn far to near, the pillar nearest, the camera's view, gain and
sensor noise)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import cv2
import numpy as np

from granvid.errors import ParameterError

if TYPE_CHECKING:
    from granvid.synth.scene import Scene

__all__ = ["render"]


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


def render(scene: Scene, t: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RGB uint8, depth uint8 and uint16 instance mask of frame ``t``."""
    cfg = scene.cfg
    if not 0 <= t < cfg.frames:
        raise ParameterError(f"frame {t} is outside the scene (0..{cfg.frames - 1})")
    img = scene._bg.copy()
    depth = scene._bg_depth.copy()
    inst = np.zeros((cfg.height, cfg.width), np.uint16)
    for o, (fy, fx), (sy, sx), m in scene._placed(t):
        spr = scene._sprites[o.id][0]
        img[fy, fx][m] = spr[sy, sx][m]
        depth[fy, fx][m] = 0.1 + 0.8 * o.depth
        inst[fy, fx][m] = o.id
    if scene._pillar_img is not None and cfg.pillar is not None:
        px, pw = cfg.pillar
        x0, x1 = max(px, 0), min(px + pw, cfg.width)
        img[:, x0:x1] = scene._pillar_img[:, x0 - px : x1 - px]
        depth[:, x0:x1] = 0.05
        inst[:, x0:x1] = 0
    if cfg.pan:
        img = scene._to_view(t, img, nearest=False)
        depth = scene._to_view(t, depth, nearest=False)
        inst = scene._to_view(t, inst, nearest=True)
    g0, g1 = cfg.gain
    gain = g0 + (g1 - g0) * (t / max(cfg.frames - 1, 1))
    img *= gain
    if cfg.noise > 0:
        rng = np.random.default_rng([scene._noise_seed, t])
        img += rng.normal(0.0, cfg.noise, img.shape).astype(np.float32)
    rgb = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    d8 = np.clip(np.rint(depth * 255.0), 0, 255).astype(np.uint8)
    if cfg.depth_mode == "ir":
        d8 = 255 - d8
    return rgb, d8, inst
