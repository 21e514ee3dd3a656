"""Trust outputs (book ch. 5): the k, f, b rows per track and frame, the frames they flag."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from granvid.io.writers import CSVWriter
from granvid.run import Step

__all__ = ["TrustFiles"]


class TrustFiles:
    """``trust.csv`` (per track and frame: ``k``, ``f``, ``b``, the extra ``columns`` such as
    ``ed``, ``flagged``) and with ``per_frame`` also ``frames.csv`` (the frame's means, the
    frame-level ``frame_columns`` such as ``aleph_i``, ``flagged``) and with ``limits``
    (``(k_min, f_max, b_max)``) ``trust.png``. The step's result is the trust rows (a list of
    dicts, :meth:`~granvid.metrics.trust.TrustScorer.update`), or carries them as ``trust``;
    a frame's own values (``aleph_i``) come as ``frame_values``. Summary: ``flagged_frames``.
    Kept for reports and ``compare``: :attr:`series` (frame, mean k, f, b, flagged) and the
    means over every row (:meth:`means`)."""

    def __init__(
        self,
        out: str | Path,
        *,
        columns: tuple[str, ...] = (),
        per_frame: bool = False,
        frame_columns: tuple[str, ...] = (),
        limits: tuple[float, float, float] | None = None,
    ) -> None:
        self.out = Path(out)
        self.columns, self.limits = columns, limits
        self.rows = CSVWriter(self.out / "trust.csv", ["frame", "id", "k", "f", "b", *columns,
                                                       "flagged"])  # fmt: skip
        self.frames = (
            CSVWriter(self.out / "frames.csv",
                      ["frame", "tracks", "k", "f", "b", *columns, *frame_columns, "flagged"])
            if per_frame
            else None
        )  # fmt: skip
        self.series: list[tuple[int, float, float, float, bool]] = []
        self._sums = np.zeros(3)
        self._extra = dict.fromkeys(columns, 0.0)  # sums of the extra columns (s, ed, ...)
        self._count = 0

    def write(self, step: Step) -> None:
        rows = getattr(step.result, "trust", step.result)
        i = step.frame.index
        for r in rows:
            self.rows.write(
                {"frame": i, **{c: r[c] for c in ("id", "k", "f", "b", *self.columns)},
                 "flagged": int(r["flagged"])}
            )  # fmt: skip
            self._sums += (r["k"], r["f"], r["b"])
            for c in self.columns:
                self._extra[c] += float(r[c])
            self._count += 1
        if not rows:
            return
        k, f, b = (float(np.mean([r[c] for r in rows])) for c in "kfb")
        flag = any(r["flagged"] for r in rows)
        self.series.append((i, k, f, b, flag))
        if self.frames is not None:
            extra = {c: float(np.nanmean([r[c] for r in rows])) for c in self.columns}
            extra.update(getattr(step.result, "frame_values", {}))
            self.frames.write(
                {"frame": i, "tracks": len(rows), "k": k, "f": f, "b": b, **extra,
                 "flagged": int(flag)}
            )  # fmt: skip

    def means(self) -> dict[str, float]:
        """Mean k, f, b (and each extra column) over every scored track and frame, and the
        share of flagged frames."""
        nan = float("nan")
        m = self._sums / self._count if self._count else np.full(3, nan)
        share = sum(s[4] for s in self.series) / len(self.series) if self.series else nan
        extra = {c: v / self._count if self._count else nan for c, v in self._extra.items()}
        return {"k": float(m[0]), "f": float(m[1]), "b": float(m[2]), **extra,
                "flagged_share": share}  # fmt: skip

    def close(self) -> dict[str, Any]:
        self.rows.close()
        files = {"trust": str(self.rows.path)}
        if self.frames is not None:
            self.frames.close()
            files["frames_csv"] = str(self.frames.path)
        if self.limits is not None and self.series:
            files["plot"] = str(self._plot(self.out / "trust.png"))
        return {"files": files, "flagged_frames": [s[0] for s in self.series if s[4]]}

    def _figure(self, *, report: bool):  # noqa: ANN202 - a matplotlib Figure
        """The k, f, b curves with the flagged frames shaded (and the limits, for the file)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        s = np.array([x[:4] for x in self.series], float)
        flags = [x[0] for x in self.series if x[4]]
        if report:
            names, size = ("k (↑)", "f (↓)", "b (↓)"), (10, 4.5)
            title = "Trust without ground truth (mean over tracks; flagged frames shaded)"
        else:
            names, size = ("k (higher is better)", "f (lower is better)",
                           "b (lower is better)"), (8, 6)  # fmt: skip
            title = "Trustability without ground truth (flagged frames shaded)"
        fig, axes = plt.subplots(3, 1, figsize=size, sharex=True)
        for j, (ax, name) in enumerate(zip(axes, names)):
            ax.plot(s[:, 0], s[:, j + 1], lw=1.2)
            if not report and self.limits is not None:
                ax.axhline(self.limits[j], color="r", ls="--", lw=0.8)
            for x in flags:
                ax.axvspan(x - 0.5, x + 0.5, color="r", alpha=0.12, lw=0)
            ax.set_ylabel(name, fontsize=8)
        axes[-1].set_xlabel("frame")
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        return fig

    def _plot(self, path: Path) -> Path:
        import matplotlib.pyplot as plt

        fig = self._figure(report=False)
        fig.savefig(path, dpi=100)
        plt.close(fig)
        return path

    def report_sections(self, summary: dict[str, Any]) -> list[tuple[str, str]]:
        """The k, f, b curves (mean over tracks) with the flagged frames shaded."""
        if not self.series:
            return []
        from granvid.io.report import figure_img

        fig = self._figure(report=True)
        return [("Trustability (book ch. 5)", figure_img(fig, alt="k, f, b over frames"))]
