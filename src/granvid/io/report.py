"""Self-contained HTML reports: one file, images inlined as data URIs, no scripts, no network.

A report is a title, a few key figures and a list of sections (heading + HTML body); helpers
turn a matplotlib figure, a JPEG or a table into inline HTML. Used by ``granvid conceptualize
--report`` and ``granvid analyze``.
"""

from __future__ import annotations

import base64
import html
import io
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from granvid.errors import SourceError

__all__ = ["figure_img", "jpeg_img", "table_html", "write_report", "timecode"]

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;
max-width:1100px;color:#222;padding:0 1em}
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.15em;margin-top:1.6em;
border-bottom:1px solid #ddd;padding-bottom:.2em}
.kpi{display:flex;flex-wrap:wrap;gap:.8em;margin:1em 0}
.kpi div{background:#f4f6f8;border-radius:6px;padding:.5em .9em;min-width:8em}
.kpi b{display:block;font-size:1.35em}
table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ddd;padding:.25em .6em;
text-align:right}th{background:#f4f6f8}td:first-child,th:first-child{text-align:left}
.thumbs{display:flex;flex-wrap:wrap;gap:.6em}.thumbs figure{margin:0;font-size:.8em}
.thumbs img{display:block;border:1px solid #ccc;max-width:260px}
.muted{color:#777;font-size:.85em}
"""


def timecode(seconds: float) -> str:
    """``HH:MM:SS.mmm`` (PySceneDetect's habit); ``--:--:--.---`` for an unknown time."""
    if not np.isfinite(seconds) or seconds < 0:
        return "--:--:--.---"
    ms = int(round(seconds * 1000))
    h, rest = divmod(ms, 3_600_000)
    m, rest = divmod(rest, 60_000)
    s, ms = divmod(rest, 1000)
    return f"{h:02d}:{m:02d}:{s:02d}.{ms:03d}"


def figure_img(fig: Any, *, alt: str = "") -> str:
    """An ``<img>`` holding a matplotlib figure as inline PNG (the figure is closed)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def jpeg_img(rgb: np.ndarray, *, width: int = 260, alt: str = "", quality: int = 80) -> str:
    """An ``<img>`` of an RGB image as inline JPEG, scaled to ``width`` pixels."""
    h, w = rgb.shape[:2]
    if w > width:
        rgb = cv2.resize(rgb, (width, max(1, round(h * width / w))), interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(
        ".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality]
    )
    if not ok:
        raise SourceError("cannot encode a JPEG thumbnail")
    data = base64.b64encode(buf.tobytes()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/jpeg;base64,{data}">'


def table_html(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A plain HTML table; floats printed with 4 significant digits."""

    def cell(v: Any) -> str:
        if isinstance(v, float | np.floating):
            return "–" if not np.isfinite(v) else f"{float(v):.4g}"
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def write_report(
    path: str | os.PathLike[str],
    title: str,
    kpis: Mapping[str, Any],
    sections: Sequence[tuple[str, str]],
    *,
    footer: str = "",
) -> Path:
    """Write the HTML file (atomically) and return its path. ``sections`` bodies are HTML."""
    from granvid import __version__

    kpi = "".join(
        f"<div>{html.escape(k)}<b>{html.escape(str(v))}</b></div>" for k, v in kpis.items()
    )
    body = "".join(f"<h2>{html.escape(h)}</h2>\n{b}\n" for h, b in sections)
    doc = (
        f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f"<h1>{html.escape(title)}</h1><div class=kpi>{kpi}</div>{body}"
        f"<p class=muted>granvid {html.escape(__version__)}. {html.escape(footer)}</p>"
        f"</body></html>\n"
    )
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_suffix(p.suffix + ".tmp")
    tmp.write_text(doc, encoding="utf-8")
    os.replace(tmp, p)
    return p
