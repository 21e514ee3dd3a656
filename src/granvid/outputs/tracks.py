"""Track outputs: the track file, the tracker's configuration and ground-truth measures.

Every box written or measured here is in the source video's pixels or the ground truth's
(both are read at the processing size through the source's ``scale``), so a file compares
directly with the sequence's own ground truth whatever ``--height`` was.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Container
from pathlib import Path
from typing import Any

import numpy as np

from granvid.io.sources import to_source
from granvid.io.writers import JSONLinesWriter, MOTWriter
from granvid.outputs.common import tracks_of
from granvid.run import Step
from granvid.types import Box, Track

__all__ = [
    "TrackFile",
    "TrackerInfo",
    "MOTMeasures",
    "OTBMeasures",
    "mot_rows",
    "tentative_boxes",
    "TrackBoxes",
]


def tentative_boxes(
    track: Track, before: int, seen: Container[int] | None = None
) -> list[tuple[int, Box]]:
    """The boxes ``track`` had before its tracker confirmed it, for the frames before
    ``before`` (the frame it is first reported in): its ``tentative`` diagnostic, the
    ``(frame, box)`` pairs where it was seen while tentative, which NRFT, GrDLODT and the
    Norfair baselines give on the first frame they report a track; the frames between two of
    them (a region missed once) by linear interpolation, those of ``seen`` only (the frames
    the run processed: ``--step`` skips some; default every frame). Empty for any other
    frame's track.

    **[decision]** (beyond the book) A file job may report a confirmed object from where it
    was first seen (``--backfill``; NRFT's default, :data:`granvid.track.registry.BACKFILLED`):
    the confirmation delay (NRFT's ``P`` hits and path test, Norfair's initialization delay)
    is the tracker making sure, not the object being absent. The live outputs (annotated
    video, events, ``watch``) cannot look back and show a track from its confirmation.

    >>> from granvid.types import Track
    >>> t = Track(7, Box(4, 0, 2, 2), diagnostics={"tentative": [(1, Box(0, 0, 2, 2)),
    ...                                                          (3, Box(2, 0, 2, 2))]})
    >>> [(f, b.x) for f, b in tentative_boxes(t, 5)]  # frames 2 and 4 missed
    [(1, 0.0), (2, 1.0), (3, 2.0), (4, 3.0)]
    >>> [f for f, _ in tentative_boxes(t, 5, seen={1, 3, 5})]  # --step 2: 2 and 4 not read
    [1, 3]
    """
    got = [(int(f), b) for f, b in track.diagnostics.get("tentative") or () if f < before]
    out: list[tuple[int, Box]] = []
    for (f0, b0), (f1, b1) in zip(got, [*got[1:], (before, track.box)]):
        a0, a1 = b0.as_array(), b1.as_array()
        out += [(f, Box(*map(float, a0 + (f - f0) / (f1 - f0) * (a1 - a0))))
                for f in range(f0, f1) if f == f0 or seen is None or f in seen]  # fmt: skip
    return out


def mot_rows(tracks: list[Track], scale: tuple[float, float]) -> list[tuple[int, Box, float]]:
    """``(id, box, conf)`` rows for :class:`~granvid.io.writers.MOTWriter`: MOTChallenge's
    1-based pixels, in the source's coordinates (:func:`granvid.io.sources.to_source`)."""
    rows = []
    for t in tracks:
        b = to_source(t.box, scale)
        rows.append((t.id, Box(b.x + 1, b.y + 1, b.w, b.h), 1.0))
    return rows


class TrackBoxes:
    """Every frame's track boxes as a run reports them, ``backfill``: a confirmed track's also
    for the frames before its confirmation (:func:`tentative_boxes`), added when it is
    confirmed — what the track file holds, so measures over it are the file's."""

    def __init__(self, backfill: bool = True) -> None:
        self.backfill = backfill
        #: frame → {track id: box (x y w h)}
        self.boxes: dict[int, dict[int, np.ndarray]] = {}

    def add(self, index: int, tracks: list[Track]) -> None:
        """The tracks reported for frame ``index`` (frames in order)."""
        now = self.boxes.setdefault(index, {})
        for t in tracks:
            now[t.id] = t.box.as_array()
            if self.backfill:
                for f, box in tentative_boxes(t, index, self.boxes):
                    self.boxes.setdefault(f, {}).setdefault(t.id, box.as_array())

    def at(self, index: int) -> tuple[list[int], np.ndarray]:
        """Frame ``index``'s track ids and their boxes (k × 4)."""
        got = self.boxes.get(index, {})
        return list(got), np.array(list(got.values()), float).reshape(-1, 4)

    def __iter__(self):  # noqa: ANN204 - the frames, in order
        return iter(sorted(self.boxes))

    def __len__(self) -> int:
        return len(self.boxes)


class TrackFile:
    """``tracks.txt`` (``fmt="mot"``: MOTChallenge, 1-based frames and pixels) or
    ``tracks.jsonl`` (``fmt="json"``: frame, id, box, state and the track's diagnostics), in the
    source's pixels (``scale``: the source's :attr:`~granvid.io.VideoSource.scale`).
    ``backfill``: a track is written from the first frame it was seen, not only from its
    confirmation (:func:`tentative_boxes`; JSON state ``tentative``); those rows are written
    when the track is confirmed, and the file is sorted by frame and id when it is closed.
    Summary: ``tracks`` (distinct ids), ``backfilled`` (rows written for frames before a
    track's confirmation)."""

    def __init__(
        self, out: str | Path, scale: tuple[float, float], fmt: str = "mot", backfill: bool = True
    ) -> None:
        out = Path(out)
        self.scale, self.fmt, self.backfill = scale, fmt, backfill
        self.writer: MOTWriter | JSONLinesWriter = (
            MOTWriter(out / "tracks.txt") if fmt == "mot" else JSONLinesWriter(out / "tracks.jsonl")
        )
        self.ids: set[int] = set()
        self.frames: set[int] = set()  # the frames written (a backfill writes only those)
        self.backfilled = 0

    def write(self, step: Step) -> None:
        tracks = tracks_of(step.result)
        self.ids |= {t.id for t in tracks}
        i = step.frame.index
        self.frames.add(i)
        earlier = [(t, tentative_boxes(t, i, self.frames)) for t in tracks] if self.backfill else []
        self.backfilled += sum(len(rows) for _, rows in earlier)
        if isinstance(self.writer, MOTWriter):
            for t, rows in earlier:
                for f, box in rows:
                    self.writer.write(f, mot_rows([Track(t.id, box)], self.scale))
            self.writer.write(i, mot_rows(tracks, self.scale))
            return
        for t, rows in earlier:
            for f, box in rows:
                box = to_source(box, self.scale)
                self.writer.write({"frame": f, "id": t.id, "box": box, "state": "tentative"})
        for t in tracks:
            self.writer.write(
                {
                    "frame": i,
                    "id": t.id,
                    "box": to_source(t.box, self.scale),
                    "state": t.state.value,
                    # a box among the diagnostics (NRFT's first_box) in the source's pixels too
                    **{
                        k: to_source(v, self.scale) if isinstance(v, Box) else v
                        for k, v in t.diagnostics.items()
                        if k != "tentative"  # the backfilled rows
                    },  # fmt: skip
                }
            )

    def close(self) -> dict[str, Any]:
        self.writer.close()
        if self.backfilled:
            _sort_rows(self.writer.path, json=self.fmt == "json")
        return {
            "files": {"tracks": str(self.writer.path)},
            "tracks": len(self.ids),
            "backfilled": self.backfilled,
        }


def _sort_rows(path: Path, *, json: bool) -> None:
    """Sort a track file's lines by (frame, id), stably, replacing it atomically."""
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    if json:
        import json as js

        def key(line: str) -> tuple[int, int]:
            r = js.loads(line)
            return int(r["frame"]), int(r["id"])
    else:

        def key(line: str) -> tuple[int, int]:
            f, i = line.split(",", 2)[:2]
            return int(f), int(i)

    tmp = path.with_name(path.name + ".sorting")
    tmp.write_text("".join(sorted(lines, key=key)), encoding="utf-8")
    tmp.replace(path)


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
    with consider = 0 ignored), scaled to the processing size by ``scale``; ``backfill``: of
    the boxes the track file holds (:class:`TrackFile`), a confirmed track's from the first
    frame it was seen (the frames are measured when the run closes). Writes ``mot.json``
    (every measure) into ``out``; summary: ``MOTA``, ``IDF1``, ``IDSW``, ``HOTA``."""

    def __init__(
        self, gt_path: str | Path, scale: tuple[float, float], out: str | Path,
        backfill: bool = True,
    ) -> None:  # fmt: skip
        from granvid.io.groundtruth import read_mot

        table = read_mot(gt_path, zero_based=True)
        self.gt = table.select(table.conf != 0).scaled(*scale)
        self.out, self.boxes = Path(out), TrackBoxes(backfill)

    def write(self, step: Step) -> None:
        self.boxes.add(step.frame.index, tracks_of(step.result))

    def summary(self) -> dict[str, Any]:
        """Every measure (py-motmetrics' names, HOTA/DetA/AssA/LocA as AUCs)."""
        from granvid.metrics.hota import HOTAAccumulator
        from granvid.metrics.mot import MOTAccumulator

        acc, hota = MOTAccumulator(), HOTAAccumulator()
        for i in self.boxes:
            oi, ob = self.gt.at(i + 1)
            ids, hb = self.boxes.at(i)
            acc.update(oi, ob, ids, hb)
            hota.update(oi, ob, ids, hb)
        m = acc.summary()
        h = hota.summary()
        m.update({k: float(h[f"{k}_AUC"]) for k in ("HOTA", "DetA", "AssA", "LocA")})
        return m

    def close(self) -> dict[str, Any]:
        if not self.boxes:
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
