"""Track outputs: the track file, the tracker's configuration and ground-truth measures.

Every box written or measured here is in the source video's pixels or the ground truth's
(both are read at the processing size through the source's ``scale``), so a file compares
directly with the sequence's own ground truth whatever ``--height`` was.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from granvid.io.sources import to_source
from granvid.io.writers import JSONLinesWriter, MOTWriter
from granvid.outputs.common import tracks_of
from granvid.run import Step
from granvid.types import Box, Track

__all__ = ["TrackFile", "TrackerInfo", "MOTMeasures", "OTBMeasures", "mot_rows"]


def mot_rows(tracks: list[Track], scale: tuple[float, float]) -> list[tuple[int, Box, float]]:
    """``(id, box, conf)`` rows for :class:`~granvid.io.writers.MOTWriter`: MOTChallenge's
    1-based pixels, in the source's coordinates (:func:`granvid.io.sources.to_source`)."""
    rows = []
    for t in tracks:
        b = to_source(t.box, scale)
        rows.append((t.id, Box(b.x + 1, b.y + 1, b.w, b.h), 1.0))
    return rows


class TrackFile:
    """``tracks.txt`` (``fmt="mot"``: MOTChallenge, 1-based frames and pixels) or
    ``tracks.jsonl`` (``fmt="json"``: frame, id, box, state and the track's diagnostics), in the
    source's pixels (``scale``: the source's :attr:`~granvid.io.VideoSource.scale`).
    Summary: ``tracks`` (distinct ids)."""

    def __init__(self, out: str | Path, scale: tuple[float, float], fmt: str = "mot") -> None:
        out = Path(out)
        self.scale, self.fmt = scale, fmt
        self.writer: MOTWriter | JSONLinesWriter = (
            MOTWriter(out / "tracks.txt") if fmt == "mot" else JSONLinesWriter(out / "tracks.jsonl")
        )
        self.ids: set[int] = set()

    def write(self, step: Step) -> None:
        tracks = tracks_of(step.result)
        self.ids |= {t.id for t in tracks}
        if isinstance(self.writer, MOTWriter):
            self.writer.write(step.frame.index, mot_rows(tracks, self.scale))
            return
        for t in tracks:
            self.writer.write(
                {
                    "frame": step.frame.index,
                    "id": t.id,
                    "box": to_source(t.box, self.scale),
                    "state": t.state.value,
                    # a box among the diagnostics (NRFT's first_box) in the source's pixels too
                    **{
                        k: to_source(v, self.scale) if isinstance(v, Box) else v
                        for k, v in t.diagnostics.items()
                    },  # fmt: skip
                }
            )

    def close(self) -> dict[str, Any]:
        self.writer.close()
        return {"files": {"tracks": str(self.writer.path)}, "tracks": len(self.ids)}


class TrackerInfo:
    """The tracker's summary keys: ``method``, ``config`` (every field of its config
    dataclass), ``camera_motion_frames`` (a :class:`~granvid.segment.camera.Stabilized`
    tracker's) and, for the rule bases of book ch. 3, ``coverage`` (the mean share of a
    frame's granules or pixels that a rule covers) and ``updates`` (rule-base updates after
    the first learning). Counts the frames in which the tracker's object map held a region
    (``moving``: NRFT's ``detections``), for the verb's notes. With ``--drop-clutter``,
    ``clutter_dropped``: the track ids the recognizer dropped."""

    def __init__(self, tracker: Any, method: str) -> None:
        self.tracker, self.method = tracker, method
        self.moving = 0

    def write(self, step: Step) -> None:
        self.moving += len(getattr(self.tracker, "detections", ())) > 0

    def close(self) -> dict[str, Any]:
        out: dict[str, Any] = {"method": self.method}
        config = getattr(self.tracker, "config", None)
        if dataclasses.is_dataclass(config):
            out["config"] = dataclasses.asdict(config)
        out["camera_motion_frames"] = list(getattr(self.tracker, "camera_motion_frames", []))
        inner = getattr(self.tracker, "tracker", self.tracker)  # Stabilized wraps it
        from granvid.recognize.clutter import ClutterFilter

        if isinstance(inner, ClutterFilter):  # --drop-clutter
            out["clutter_dropped"] = len(inner.ever_dropped)
        if hasattr(inner, "updates"):  # a rule base (book ch. 3)
            cov = [r["coverage"] for r in inner.log if "coverage" in r]
            out["coverage"] = round(float(sum(cov) / len(cov)), 6) if cov else None
            out["updates"] = int(inner.updates)
        return out


def _rounded(m: dict[str, Any], h: dict[str, Any]) -> dict[str, Any]:
    return {
        "MOTA": round(float(m["MOTA"]), 6),
        "IDF1": round(float(m["IDF1"]), 6),
        "IDSW": int(m["IDSW"]),
        "HOTA": round(float(h["HOTA_AUC"]), 6),
    }


class MOTMeasures:
    """CLEAR MOT, identity and HOTA against a MOTChallenge ground truth (``gt_path``; rows
    with consider = 0 ignored), scaled to the processing size by ``scale``. Writes
    ``mot.json`` (every measure) into ``out``; summary: ``MOTA``, ``IDF1``, ``IDSW``, ``HOTA``."""

    def __init__(self, gt_path: str | Path, scale: tuple[float, float], out: str | Path) -> None:
        from granvid.io.groundtruth import read_mot
        from granvid.metrics.hota import HOTAAccumulator
        from granvid.metrics.mot import MOTAccumulator

        table = read_mot(gt_path, zero_based=True)
        self.gt = table.select(table.conf != 0).scaled(*scale)
        self.acc, self.hota = MOTAccumulator(), HOTAAccumulator()
        self.out, self.n = Path(out), 0

    def write(self, step: Step) -> None:
        tracks = tracks_of(step.result)
        oi, ob = self.gt.at(step.frame.index + 1)
        hb = np.array([t.box.as_array() for t in tracks]).reshape(-1, 4)
        ids = [t.id for t in tracks]
        self.acc.update(oi, ob, ids, hb)
        self.hota.update(oi, ob, ids, hb)
        self.n += 1

    def summary(self) -> dict[str, Any]:
        """Every measure (py-motmetrics' names, HOTA/DetA/AssA/LocA as AUCs)."""
        m = self.acc.summary()
        h = self.hota.summary()
        m.update({k: float(h[f"{k}_AUC"]) for k in ("HOTA", "DetA", "AssA", "LocA")})
        return m

    def close(self) -> dict[str, Any]:
        if not self.n:
            return {}
        m = self.summary()
        path = self.out / "mot.json"
        path.write_text(json.dumps(m, indent=2, default=float) + "\n")
        return {"files": {"measures": str(path)}, **_rounded(m, {"HOTA_AUC": m["HOTA"]})}


class OTBMeasures:
    """OTB one-pass evaluation of a one-target track against ``groundtruth_rect.txt`` (scaled
    by ``scale``). Ground truth shorter than the run: the frames that have a box are evaluated
    and a note says how many (``evaluated_frames``), before tracking when ``last_index`` (the
    last frame the source will give) shows it; longer: a note says so. Writes ``otb.json``;
    summary: ``mean_iou``, ``success_auc``, ``precision_20``."""

    def __init__(
        self,
        gt_path: str | Path,
        scale: tuple[float, float],
        out: str | Path,
        *,
        last_index: int | None = None,
    ) -> None:
        from granvid.io.groundtruth import read_otb, scale_boxes

        self.path = gt_path
        self.gt = scale_boxes(read_otb(gt_path), *scale)
        self.out = Path(out)
        self.rows: list[tuple[int, np.ndarray]] = []
        self.beyond = 0
        self.warned = last_index is not None and last_index >= len(self.gt)
        if self.warned:
            print(
                f"granvid: note: {gt_path} has {len(self.gt)} boxes but the video runs to frame "
                f"{last_index}; only the frames with a box are evaluated",
                file=sys.stderr,
            )

    def write(self, step: Step) -> None:
        i = step.frame.index
        if i >= len(self.gt):
            self.beyond += 1
            return
        tracks = tracks_of(step.result)
        self.rows.append((i, tracks[0].box.as_array() + np.array([1.0, 1.0, 0, 0])))

    def close(self) -> dict[str, Any]:
        from granvid.metrics.tracking import otb_ope

        if self.beyond and not self.warned:
            print(
                f"granvid: note: {self.path} has {len(self.gt)} boxes; the {self.beyond} "
                f"frame(s) after them are not evaluated",
                file=sys.stderr,
            )
        if not self.rows:
            return {}
        idx = np.array([i for i, _ in self.rows])
        if not self.beyond and idx.max() + 1 < len(self.gt):
            print(
                f"granvid: note: {self.path} has {len(self.gt)} boxes; the run covered "
                f"frames up to {idx.max()} only",
                file=sys.stderr,
            )
        full = otb_ope(np.array([b for _, b in self.rows]), self.gt[idx]).summary()
        path = self.out / "otb.json"
        path.write_text(json.dumps(full, indent=2) + "\n")
        keep = ("mean_iou", "success_auc", "precision_20")
        return {
            "files": {"measures": str(path)},
            "evaluated_frames": len(self.rows),
            **{k: round(v, 6) for k, v in full.items() if k in keep},
        }
