"""``report.html``: one page from the run's summary and the other outputs' sections.

:class:`Report` is written after the summary is assembled (``finish``), so its key numbers are
the run's own; each *part* (an output with ``report_sections(summary)``: :class:`TrackLives`,
:class:`~granvid.outputs.TrustFiles`, :class:`~granvid.outputs.ConceptFiles`,
:class:`StageTimes`) adds its sections in order.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from granvid.io.report import table_html, write_report
from granvid.io.writers import CSVWriter
from granvid.outputs.common import tracks_of
from granvid.run import Step

__all__ = ["Report", "TrackLives", "StageTimes", "kpis"]

#: summary key -> (label, how to show it), in the order the report shows them
_KPIS: dict[str, tuple[str, Any]] = {
    "frames": ("frames", None),
    "tracks": ("tracks", None),
    "events": ("events", None),
    "highlights": ("highlight frames", None),
    "reduction": ("no further processing", lambda v: f"{100 * v:.1f} %"),
    "flagged_frames": ("frames flagged by trust", len),
    "fps": ("fps", None),
    "MOTA": ("MOTA", lambda v: f"{v:.3f}"),
    "IDF1": ("IDF1", lambda v: f"{v:.3f}"),
    "IDSW": ("IDSW", None),
    "HOTA": ("HOTA", lambda v: f"{v:.3f}"),
}


def kpis(summary: dict[str, Any]) -> dict[str, Any]:
    """The report's headline numbers: every summary key of :data:`_KPIS` the run has."""
    out = {}
    for key, (label, show) in _KPIS.items():
        if summary.get(key) is not None:
            out[label] = show(summary[key]) if show else summary[key]
        if key == "events" and summary.get("labelled_events") is not None:  # --gt-events
            n = len(summary["labelled_events"])
            out["labelled events found (±2)"] = f"{summary['labelled_found']} of {n}"
    return out


class Report:
    """``path`` (``report.html``) titled ``title``, from ``parts`` (see the module docstring)."""

    def __init__(self, path: str | Path, title: str, parts: Sequence[Any], *, footer: str = ""):
        self.path, self.title, self.parts, self.footer = Path(path), title, parts, footer

    def write(self, step: Step) -> None:
        """Nothing per frame: the parts keep what the report shows."""

    def close(self) -> dict[str, Any]:
        return {}

    def finish(self, summary: dict[str, Any]) -> dict[str, str]:
        sections = [s for p in self.parts for s in p.report_sections(summary)]
        write_report(self.path, self.title, kpis(summary), sections, footer=self.footer)
        return {"report": str(self.path)}


class TrackLives:
    """Per track: first and last frame, frames seen, its most frequent motion class, mean k
    and b (the report's track table)."""

    def __init__(self) -> None:
        self.lives: dict[int, dict[str, Any]] = {}

    def write(self, step: Step) -> None:
        i = step.frame.index
        for t in tracks_of(step.result):
            life = self.lives.setdefault(
                t.id, {"first": i, "frames": 0, "classes": {}, "k": [], "b": []}
            )
            life["last"] = i
            life["frames"] += 1
            if t.motion_class:
                life["classes"][t.motion_class] = life["classes"].get(t.motion_class, 0) + 1
            if "k" in t.diagnostics:
                life["k"].append(t.diagnostics["k"])
                life["b"].append(t.diagnostics["b"])

    def close(self) -> dict[str, Any]:
        return {}

    def report_sections(self, summary: dict[str, Any]) -> list[tuple[str, str]]:
        rows = []
        for tid, life in sorted(self.lives.items()):
            cls = max(life["classes"], key=life["classes"].get) if life["classes"] else "–"
            rows.append(
                [tid, life["first"], life["last"], life["frames"], cls,
                 float(np.mean(life["k"])) if life["k"] else float("nan"),
                 float(np.mean(life["b"])) if life["b"] else float("nan")]
            )  # fmt: skip
        head = ["track", "first frame", "last frame", "frames", "main motion class",
                "mean k (↑)", "mean b (↓)"]  # fmt: skip
        body = table_html(head, rows) if rows else "<p>No track was confirmed.</p>"
        return [(f"Tracks ({summary.get('method', 'nrft')})", body)]


class StageTimes:
    """``stages.csv``: per frame the tracks, objects, new events and each stage's
    milliseconds (the result's ``timings``); the report's "time per stage" table."""

    STAGES = ("track", "concept", "trust")

    def __init__(self, out: str | Path) -> None:
        self.writer = CSVWriter(
            Path(out) / "stages.csv",
            ["frame", "tracks", "objects", "events", *(f"ms_{s}" for s in self.STAGES)],
        )
        self.seconds = dict.fromkeys(self.STAGES, 0.0)
        self.n = 0

    def write(self, step: Step) -> None:
        r = step.result
        for k, v in r.timings.items():
            self.seconds[k] += v
        self.n += 1
        self.writer.write(
            {
                "frame": step.frame.index,
                "tracks": len(r.tracks),
                "objects": len(r.concept.objects),
                "events": sum(e.type == "new" for e in r.events),
                **{f"ms_{k}": 1000 * v for k, v in r.timings.items()},
            }
        )

    def close(self) -> dict[str, Any]:
        self.writer.close()
        return {"files": {"stages": str(self.writer.path)}}

    def report_sections(self, summary: dict[str, Any]) -> list[tuple[str, str]]:
        n = max(self.n, 1)
        rows = [[k, 1000 * v / n] for k, v in self.seconds.items()]
        rows.append(["total", 1000 * sum(self.seconds.values()) / n])
        return [("Time per stage", table_html(["stage", "ms / frame"], rows))]
