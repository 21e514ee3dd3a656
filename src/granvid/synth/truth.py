"""Ground truth of a synthetic scene: per frame and object the amodal and visible boxes,
visibility, occlusion and motion state, and the labelled events (book ch. 7's sudden changes
among them). See :mod:`granvid.synth.scene` for the meaning of every field."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from granvid.synth.scenarios import ObjectSpec

if TYPE_CHECKING:
    from granvid.synth.scene import Scene

__all__ = ["EVENT_TYPES", "ground_truth", "velocity_event"]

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


def ground_truth(scene: Scene) -> tuple[list[list[dict[str, Any]]], list[dict[str, Any]]]:
    cfg = scene.cfg
    records: list[list[dict[str, Any]]] = []
    events: list[dict[str, Any]] = []
    seen: set[int] = set()
    hidden: dict[int, bool] = {}
    prev_vel: dict[int, np.ndarray] = {}
    in_frame_prev: dict[int, bool] = {}
    for t in range(cfg.frames):
        world = scene._render_instances(t)
        inst = scene._to_view(t, world, nearest=True)
        m = scene.view(t)  # scene -> frame pixels (the identity but for pan)
        zoom = m[0, 0]
        ids, counts = np.unique(inst, return_counts=True)
        vis_count = dict(zip(ids.tolist(), counts.tolist()))
        if cfg.pan:  # hidden by something nearer is a matter of the scene, not the view
            ids, counts = np.unique(world, return_counts=True)
        world_count = dict(zip(ids.tolist(), counts.tolist()))
        recs = []
        for o in scene.objects:
            pos = scene._paths[o.id][t]
            if np.isnan(pos[0]):
                continue
            w, h = o.size
            x, y = float(np.round(pos[0])), float(np.round(pos[1]))
            inside = in_frame_pixels(scene, o, x, y)
            total = int(scene._sprites[o.id][1].sum())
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
                    scene._paths[o.id][t] - scene._paths[o.id][t - 1]
                    if t > o.start
                    else np.zeros(2)
                )
                vel = np.asarray(segment_velocity(o, t - o.start))
                state = "moving" if np.any(np.abs(vel) > 1e-9) else "stopped"
                del step
                if o.id in prev_vel:
                    ev = velocity_event(prev_vel[o.id], vel)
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


def segment_velocity(o: ObjectSpec, k: int) -> tuple[float, float]:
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


def in_frame_pixels(scene: Scene, o: ObjectSpec, x: float, y: float) -> int:
    _, mask = scene._sprites[o.id]
    sl = scene._placement(o, x, y)
    if sl is None:
        return 0
    (fy, fx), (sy, sx) = sl
    return int(mask[sy, sx].sum())


def velocity_event(v0: np.ndarray, v1: np.ndarray) -> str | None:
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
