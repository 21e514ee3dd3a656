"""Writing conceptualization results as they come (``granvid conceptualize`` / ``analyze``).

:class:`ConceptFiles` takes one :class:`~granvid.concept.FrameConcept` per frame (the step's
result, or its ``concept``) and writes, flushed per frame so a killed run keeps what it made:

* ``events.jsonl`` — one line per event message (``type`` new / update / end, ``event_id``,
  ``label`` — ``sudden-change``, or ``object`` for an object's ``new`` / ``end`` with tracked
  objects — ``object_id``, ``frame``, ``change_frame``, ``timecode``, ``box``, ``class``, ``ME``,
  ``cause``);
* ``frames.csv`` — per frame ``P`` (used and the book's rule), ``Thr_t``, object count, class
  counts, the largest ME, highlight flag and the time the conceptualizer took;
* ``objects.csv`` — per frame and object: id, class, ME, VR, AR, box (class and ME empty for
  a track its tracker coasts: ``ConceptConfig.class_coasted``);
* ``highlights/`` — JPEG of every highlight frame (ME > 0.9) and ``highlights.csv`` with
  timecodes (HH:MM:SS.mmm);
* at ``close`` the ``end`` messages of the events still open (``end``: the conceptualizer's
  :meth:`~granvid.concept.Conceptualizer.close`).

Event thumbnails and highlight JPEGs show ``draw(step)`` (the annotated frame) when given.

It keeps only what the report needs (per-frame maxima and a bounded number of thumbnails).
Boxes are written in the source video's pixels: ``scale`` is the source's
:attr:`~granvid.io.sources.VideoSource.scale` (:func:`~granvid.io.sources.to_source`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from granvid.concept.conceptualizer import OBJECT, FrameConcept
from granvid.concept.entropy import CONT_MOV, RND_MOV, SUDD_CHNG
from granvid.io.report import figure_img, jpeg_img, table_html, timecode
from granvid.io.sources import to_source
from granvid.io.writers import CSVWriter, JSONLinesWriter, stamp
from granvid.run import Step
from granvid.types import Event, Frame

__all__ = ["ConceptFiles"]


class ConceptFiles:
    """See the module docstring. ``thumbs`` bounds the event thumbnails kept for the report;
    ``scale``: the source's :attr:`~granvid.io.VideoSource.scale`."""

    def __init__(
        self,
        out: str | Path,
        *,
        scale: tuple[float, float] = (1.0, 1.0),
        end: Callable[[int, float], list[Event]] | None = None,
        draw: Callable[[Step], np.ndarray] | None = None,
        thumbs: int = 24,
        highlight_jpegs: bool = True,
        thresholds: tuple[float, float] = (0.2, 0.9),
        labelled: list[int] | None = None,
        tol: int = 2,
        lifecycle: bool = False,
    ) -> None:
        self.out = Path(out)
        self.scale, self.end, self.draw = scale, end, draw
        self.cont_max, self.sudden_min = thresholds
        self.labelled, self.tol = (None if labelled is None else sorted(labelled)), tol
        self.last: Frame | None = None
        self.out.mkdir(parents=True, exist_ok=True)
        self.events = JSONLinesWriter(self.out / "events.jsonl")
        self.frames = CSVWriter(
            self.out / "frames.csv",
            ["frame", "timecode", "P", "P_rule", "thr_t", "objects", CONT_MOV, RND_MOV, SUDD_CHNG,
             "max_me", "highlight", "ms"],
        )  # fmt: skip
        self.objects = CSVWriter(
            self.out / "objects.csv",
            ["frame", "id", "class", "me", "vr", "ar", "x", "y", "w", "h"],
        )
        self.highlight_jpegs = highlight_jpegs
        self._hl: CSVWriter | None = None
        self.thumbs_max = thumbs
        self.thumbs: list[tuple[int, str, str]] = []  # frame, caption, <img>
        self.timeline: list[tuple[int, float, dict[str, int]]] = []
        self.n = 0
        self.highlights = 0
        self.event_frames: list[int] = []
        self.event_count = 0
        #: the objects' life-cycle events (change frames of ``new`` and ``end``); None: off
        self.lifecycle: dict[str, list[int]] | None = {"new": [], "end": []} if lifecycle else None
        self.object_rows: list[list[Any]] = []
        self.seconds = 0.0

    @property
    def files(self) -> dict[str, str]:
        f = {
            "events": str(self.out / "events.jsonl"),
            "frames_csv": str(self.out / "frames.csv"),
            "objects_csv": str(self.out / "objects.csv"),
        }
        if self._hl is not None:
            f["highlights"] = str(self.out / "highlights.csv")
            f["highlight_frames"] = str(self.out / "highlights")
        return f

    def write(self, step: Step) -> None:
        fc = getattr(step.result, "concept", step.result)
        image = None
        if self.draw is not None and (fc.events or fc.highlight):
            image = self.draw(step)
        self.add(step.frame, fc, image)

    def add(self, frame: Frame, fc: FrameConcept, annotated: np.ndarray | None = None) -> None:
        """Record one frame's concept (``annotated``: the picture for thumbnails/JPEGs)."""
        self.last = frame
        tc = timecode(frame.timestamp)
        counts = fc.counts()
        self.n += 1
        self.seconds += fc.seconds
        self.timeline.append((fc.index, fc.max_me, counts))
        self.frames.write(
            {
                "frame": fc.index,
                "timecode": tc,
                "P": fc.P,
                "P_rule": fc.P_rule,
                "thr_t": fc.thr_t,
                "objects": len(fc.objects),
                **counts,
                "max_me": fc.max_me,
                "highlight": int(fc.highlight),
                "ms": 1000 * fc.seconds,
            }
        )
        for o in fc.objects:
            d = o.diagnostics
            b = to_source(o.box, self.scale)
            self.objects.write(
                {
                    "frame": fc.index,
                    "id": o.id,
                    "class": o.motion_class,
                    "me": o.motion_entropy,
                    "vr": d["VR"],
                    "ar": d["AR"],
                    "x": b.x,
                    "y": b.y,
                    "w": b.w,
                    "h": b.h,
                }
            )
        image = annotated if annotated is not None else frame.image
        for e in fc.events:
            self.events.write(_record(e, e.frame, tc, e.timestamp, self.scale))
            if e.label == OBJECT:
                self._object_event(e)
            elif e.type == "new":
                self.event_count += 1
                self.event_frames.append(int(e.info["change_frame"]))
                if len(self.thumbs) < self.thumbs_max:
                    cap = f"event {e.info['event_id']} · frame {e.frame} · {tc} · ME {e.score:.2f}"
                    self.thumbs.append((e.frame, cap, jpeg_img(image, alt=cap)))
        if fc.highlight:
            self.highlights += 1
            if self.highlight_jpegs:
                if self._hl is None:
                    (self.out / "highlights").mkdir(exist_ok=True)
                    self._hl = CSVWriter(
                        self.out / "highlights.csv", ["frame", "timecode", "max_me", "file"]
                    )
                name = f"highlights/{fc.index:06d}.jpg"
                shown = stamp(image, f"frame {fc.index}  {tc}  ME {fc.max_me:.2f}")
                cv2.imwrite(
                    str(self.out / name),
                    cv2.cvtColor(shown, cv2.COLOR_RGB2BGR),
                    [cv2.IMWRITE_JPEG_QUALITY, 88],
                )
                self._hl.write(
                    {"frame": fc.index, "timecode": tc, "max_me": fc.max_me, "file": name}
                )

    def _object_event(self, e: Event) -> None:
        if self.lifecycle is None:  # the conceptualizer raises them though nobody said so
            self.lifecycle = {"new": [], "end": []}
        f = int(e.info["change_frame"])
        self.lifecycle[e.type].append(f)
        if len(self.object_rows) < self.thumbs_max * 10:  # bounded, for the report's table
            self.object_rows.append([e.info["event_id"], e.object_id, e.type, f, e.frame,
                                     e.info.get("cause") or ""])  # fmt: skip

    def _end_events(self) -> None:
        """Write the ``end`` messages of the events still open."""
        if self.end is None or self.last is None:
            return
        i, ts = self.last.index, self.last.timestamp
        for e in self.end(i, ts):
            self.events.write(_record(e, i, timecode(ts), ts, self.scale))
            if e.label == OBJECT:
                self._object_event(e)

    def _found(self) -> list[int | None]:
        """Per labelled frame, the nearest event frame within ``tol`` (None: missed)."""
        out: list[int | None] = []
        for f in self.labelled or ():
            near = [g for g in self.event_frames if abs(g - f) <= self.tol]
            out.append(min(near, key=lambda g: abs(g - f)) if near else None)
        return out

    def summary(self) -> dict[str, Any]:
        """``events``, ``event_frames`` (sudden changes), ``highlights``, ``reduction`` (README
        keys); ``object_events`` (``new`` / ``end`` counts of the objects' life-cycle events) and
        ``object_event_frames`` (their change frames), None when they are off; with labelled frames
        ``labelled_events`` and ``labelled_found`` (within ``tol`` frames)."""
        s = {
            "events": self.event_count,
            "event_frames": sorted(self.event_frames),
            "object_events": None
            if self.lifecycle is None
            else {k: len(v) for k, v in self.lifecycle.items()},
            "object_event_frames": None
            if self.lifecycle is None
            else {k: sorted(v) for k, v in self.lifecycle.items()},
            "highlights": self.highlights,
            "reduction": round(1.0 - self.highlights / self.n, 4) if self.n else None,
        }
        if self.labelled is not None:
            s["labelled_events"] = list(self.labelled)
            s["labelled_found"] = sum(f is not None for f in self._found())
        return s

    def close(self) -> dict[str, Any]:
        """End the open events, close the files; the summary keys and files."""
        try:
            self._end_events()
        finally:
            for w in (self.events, self.frames, self.objects, self._hl):
                if w is not None:
                    w.close()
        return {"files": self.files, **self.summary()}

    # -- report ----------------------------------------------------------------------------------
    def report_sections(self, summary: dict[str, Any]) -> list[tuple[str, str]]:
        """HTML sections: ME timeline, events, Table 7.4-style reduction, timing."""
        fps = summary.get("fps")
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        out: list[tuple[str, str]] = []
        if self.timeline:
            fr = np.array([t[0] for t in self.timeline])
            me = np.array([t[1] for t in self.timeline])
            fig, (a1, a2) = plt.subplots(
                2, 1, figsize=(10, 4.2), sharex=True, gridspec_kw={"height_ratios": [2, 1]}
            )
            a1.plot(fr, me, lw=1, color="#444")
            # the thresholds the decision used (the conceptualizer's cont_max / sudden_min)
            a1.axhline(self.sudden_min, color="#2a6", ls="--", lw=0.8,
                       label=f"ME {self.sudden_min:g} (sudden change above)")  # fmt: skip
            a1.axhline(self.cont_max, color="#c33", ls=":", lw=0.8,
                       label=f"ME {self.cont_max:g} (continuous at or below)")  # fmt: skip
            for k, f in enumerate(sorted(self.event_frames)):
                a1.axvline(f, color="#2a6", alpha=0.35, lw=2, label="event" if k == 0 else None)
            for k, f in enumerate(self.labelled or ()):
                a1.axvline(f, color="#15c", ls="--", lw=0.9,
                           label="labelled change" if k == 0 else None)  # fmt: skip
            a1.set_ylabel("max ME")
            a1.set_ylim(-0.02, 1.05)
            a1.legend(fontsize=7, loc="upper right")
            for cls, col in ((CONT_MOV, "#e61e1e"), (RND_MOV, "#a032c8"), (SUDD_CHNG, "#1ec83c")):
                a2.plot(fr, [t[2][cls] for t in self.timeline], lw=1, color=col, label=cls)
            a2.set_ylabel("objects")
            a2.set_xlabel("frame")
            a2.legend(fontsize=7, ncol=3, loc="upper right")
            fig.tight_layout()
            out.append(("Motion entropy over time", figure_img(fig, alt="ME timeline")))
        if self.thumbs:
            figs = "".join(
                f"<figure>{img}<figcaption>{cap}</figcaption></figure>"
                for _, cap, img in self.thumbs
            )
            more = (
                f"<p class=muted>first {len(self.thumbs)} of {self.event_count} events</p>"
                if self.event_count > len(self.thumbs)
                else ""
            )
            out.append(
                ("Probable events (sudden changes)", f"<div class=thumbs>{figs}</div>{more}")
            )
        else:
            out.append(("Probable events (sudden changes)", "<p>No sudden change detected.</p>"))
        if self.lifecycle is not None:
            n = sum(len(v) for v in self.lifecycle.values())
            more = f"<p class=muted>first {len(self.object_rows)} of {n}</p>" if n > len(
                self.object_rows) else ""  # fmt: skip
            head = (
                f"<p>{len(self.lifecycle['new'])} objects appeared, "
                f"{len(self.lifecycle['end'])} ended (an object's frame: the first or last "
                "frame its tracker saw it; raised at: the frame the event was sent).</p>"
            )
            cols = ["event", "object", "type", "frame", "raised at", "cause"]
            out.append(("Objects coming and going", head + table_html(cols, self.object_rows)
                        + more))  # fmt: skip
        if self.labelled is not None:
            found = self._found()
            rows = [[f, "–" if g is None else g, "missed" if g is None else "found"]
                    for f, g in zip(self.labelled, found)]  # fmt: skip
            n_found = sum(g is not None for g in found)
            head = (
                f"<p><b>Found {n_found} of {len(found)} labelled events</b> (an event within "
                f"±{self.tol} frames of the labelled change).</p>"
            )
            body = table_html(["labelled frame", "event frame", ""], rows) if rows else ""
            out.append(("Labelled events", head + body))
        s = self.summary()
        red = table_html(
            ["frames", f"highlight frames (ME > {self.sudden_min:g})",
             "frames needing no further processing",
             "share"],
            [[self.n, self.highlights, self.n - self.highlights,
              f"{100 * s['reduction']:.1f} %" if s["reduction"] is not None else "–"]],
        )  # fmt: skip
        out.append(("Reduction (book Table 7.4)", red))
        ms = 1000 * self.seconds / self.n if self.n else float("nan")
        out.append(
            (
                "Timing",
                table_html(
                    ["stage", "ms / frame", "frames / s"],
                    [["conceptualization", ms, 1000 / ms if ms > 0 else float("nan")]]
                    + ([["whole run", 1000 / fps, fps]] if fps else []),
                ),
            )
        )
        return out


def _record(
    e: Any, frame: int, tc: str, timestamp: float, scale: tuple[float, float]
) -> dict[str, Any]:
    """One ``events.jsonl`` line (its box in the source's pixels)."""
    return {
        "type": e.type,
        "event_id": e.info["event_id"],
        "label": e.info["label"],
        "object_id": e.object_id,
        "frame": frame,
        "change_frame": e.info["change_frame"],
        "timecode": tc,
        "timestamp": timestamp,
        "box": None if e.box is None else to_source(e.box, scale),
        "class": e.info["class"],
        "ME": e.score,
        "cause": e.info.get("cause"),
    }
