"""``granvid describe``'s files: the Z-number scene description of each frame (SPEC §6.3).

:class:`Descriptions` reads the recognized tracks of each step (their ``label``,
``label_score`` and ``static`` diagnostics, written by GrDLODT or by a labelling
:class:`~granvid.recognize.clutter.ClutterFilter`) as :class:`~granvid.recognize.Region`\\ s
and writes

* ``descriptions.jsonl`` — per frame: the regions (id, box in the source's pixels, label,
  score, moving, category and certainty), the scene's Z-number and the sentences;
* ``descriptions.csv`` — per frame: scene, its certainty and score, the number of recognized
  regions, the sentences joined by `` | ``;
* ``windows.csv`` — per window of ``window`` frames: each category's windowed Z-number
  (:func:`~granvid.recognize.window_scores`: mean score where present × share of frames);

and the report's "Scene description" section (each window's Z-numbers and its most frequent
sentences). Summary keys: ``described_frames`` (frames with at least one sentence) and
``scenes`` (frames per scene).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

from granvid.io.report import table_html
from granvid.io.writers import CSVWriter, JSONLinesWriter
from granvid.outputs.common import tracks_of
from granvid.run import Step

__all__ = ["Descriptions"]


class Descriptions:
    """The description files (module docstring) under ``out``; boxes scaled back by
    ``scale`` (the source's processing scale, x and y)."""

    def __init__(
        self, out: str | Path, rules: Any = None, *, window: int = 15,
        scale: tuple[float, float] = (1.0, 1.0),
    ) -> None:  # fmt: skip
        from granvid.errors import ParameterError
        from granvid.recognize import ZRules

        if window < 1:
            raise ParameterError(f"--window must be >= 1 frame, got {window}")
        out = Path(out)
        self.rules = rules if rules is not None else ZRules.load()
        self.window, self.scale = int(window), scale
        self.jsonl = JSONLinesWriter(out / "descriptions.jsonl")
        self.csv = CSVWriter(out / "descriptions.csv",
                             ["frame", "timestamp", "scene", "certainty", "score", "regions",
                              "sentences"])  # fmt: skip
        self.windows = CSVWriter(out / "windows.csv",
                                 ["first_frame", "last_frame", "category", "certainty",
                                  "score"])  # fmt: skip
        self._scores: list[dict[str, float]] = []
        self._sentences: Counter[str] = Counter()
        self._first: int | None = None
        self._last = 0
        self._rows: list[list[Any]] = []
        self.scenes: Counter[str] = Counter()
        self.described = 0

    def write(self, step: Step) -> None:
        from granvid.recognize import Region, describe_frame

        sx, sy = self.scale
        regions, tracks = [], []
        for t in tracks_of(step.result):
            label, score = t.diagnostics.get("label"), t.diagnostics.get("label_score")
            if label is None or score is None:
                continue  # not recognized yet
            regions.append(Region(label, float(score), not t.diagnostics.get("static", False)))
            tracks.append(t)
        d = describe_frame(regions, self.rules)
        i = step.frame.index
        rows = []
        for t, r in zip(tracks, d["regions"]):
            z = r["z"]
            b = t.box.scale(1 / sx, 1 / sy).as_array()
            rows.append({"id": t.id, "box": [round(float(v), 2) for v in b], "label": r["label"],
                         "score": round(float(t.diagnostics["label_score"]), 4),
                         "moving": r["moving"], "category": z.value if z else None,
                         "certainty": z.term if z else None})  # fmt: skip
        scene = d["scene"]
        self.jsonl.write({"frame": i, "timestamp": step.frame.timestamp, "regions": rows,
                          "scene": scene.value, "scene_certainty": scene.term,
                          "scene_score": round(scene.score, 4),
                          "sentences": d["sentences"]})  # fmt: skip
        self.csv.write({"frame": i, "timestamp": round(step.frame.timestamp, 3),
                        "scene": scene.value, "certainty": scene.term,
                        "score": round(scene.score, 4), "regions": len(rows),
                        "sentences": " | ".join(d["sentences"])})  # fmt: skip
        self.scenes[scene.value] += 1
        self.described += bool(d["sentences"])
        if self._first is None:
            self._first = i
        self._last = i
        best: dict[str, float] = {}
        for r in regions:
            best[r.label] = max(best.get(r.label, 0.0), r.score)
        self._scores.append(best)
        self._sentences.update(set(d["sentences"]))
        if len(self._scores) == self.window:
            self._flush()

    def _flush(self) -> None:
        from granvid.recognize import window_scores

        if not self._scores:
            return
        zs = window_scores(self._scores, self.rules)
        for cat, z in zs.items():
            self.windows.write({"first_frame": self._first, "last_frame": self._last,
                                "category": cat, "certainty": z.term,
                                "score": round(z.score, 4)})  # fmt: skip
        common = [s for s, _ in self._sentences.most_common(2)]
        self._rows.append([f"{self._first}–{self._last}",
                           ", ".join(str(z) for z in zs.values()) or "–",
                           "; ".join(common) or "–"])  # fmt: skip
        self._scores, self._sentences, self._first = [], Counter(), None

    def close(self) -> dict[str, Any]:
        self._flush()
        for w in (self.jsonl, self.csv, self.windows):
            w.close()
        return {
            "described_frames": self.described,
            "scenes": dict(self.scenes),
            "files": {"descriptions": str(self.jsonl.path), "descriptions_csv": str(self.csv.path),
                      "windows": str(self.windows.path)},
        }  # fmt: skip

    def report_sections(self, summary: dict[str, Any]) -> list[tuple[str, str]]:
        head = ["frames", "windowed Z-numbers (category, certainty)", "most frequent sentences"]
        body = (table_html(head, self._rows) if self._rows
                else "<p>No region was recognized.</p>")  # fmt: skip
        return [(f"Scene description ({self.window}-frame windows)", body)]
