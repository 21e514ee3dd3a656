"""The two generic outputs: a per-frame CSV table and an annotated video."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from granvid.io.writers import CSVWriter, VideoWriter
from granvid.run import Step
from granvid.types import Track

__all__ = ["Table", "AnnotatedVideo", "PictureFiles", "tracks_of"]


def tracks_of(result: Any) -> list[Track]:
    """The tracks of a stage's result: a :class:`~granvid.types.FrameResult` (or one of its
    subclasses) or a plain list of tracks."""
    return list(getattr(result, "tracks", result))


class Table:
    """``path`` as CSV with ``fields``; ``row(step)`` gives the frame's row, a list of rows, or
    None (nothing for this frame). ``key``: its name under ``files`` in summary.json."""

    def __init__(
        self,
        path: str | Path,
        fields: Sequence[str],
        row: Callable[[Step], Mapping[str, Any] | list[Mapping[str, Any]] | None],
        *,
        key: str = "frames_csv",
    ) -> None:
        self.writer = CSVWriter(path, fields)
        self.row, self.key = row, key

    def write(self, step: Step) -> None:
        rows = self.row(step)
        for r in [rows] if isinstance(rows, Mapping) else rows or ():
            self.writer.write(r)

    def close(self) -> dict[str, Any]:
        self.writer.close()
        return {"files": {self.key: str(self.writer.path)}}


class AnnotatedVideo:
    """An MP4 (``path``, at ``fps``) of ``draw(step)`` for every frame (a frame whose picture
    is None is left out); opened at the first picture, with its size. ``key``: its name under
    ``files``."""

    def __init__(
        self,
        path: str | Path,
        fps: float,
        draw: Callable[[Step], np.ndarray | None],
        *,
        key: str = "video",
    ) -> None:
        self.path, self.fps, self.draw, self.key = Path(path), fps, draw, key
        self._video: VideoWriter | None = None

    def write(self, step: Step) -> None:
        picture = self.draw(step)
        if picture is None:
            return
        if self._video is None:
            self._video = VideoWriter(self.path, self.fps, (picture.shape[1], picture.shape[0]))
        self._video.write(picture)

    def close(self) -> dict[str, Any]:
        if self._video is None:
            return {}
        self._video.close()
        return {"files": {self.key: str(self.path)}}


class PictureFiles:
    """One PNG per frame, ``out/<prefix>%06d.png`` (the frame's index), of ``picture(step)``
    (RGB; a frame whose picture is None is left out). Summary files: ``first_picture``."""

    def __init__(
        self, out: str | Path, picture: Callable[[Step], np.ndarray | None], *, prefix: str
    ) -> None:
        self.out, self.picture, self.prefix = Path(out), picture, prefix
        self.first: Path | None = None
        self.n = 0

    def write(self, step: Step) -> None:
        import cv2

        pic = self.picture(step)
        if pic is None:
            return
        p = self.out / f"{self.prefix}{step.frame.index:06d}.png"
        if not cv2.imwrite(str(p), cv2.cvtColor(pic, cv2.COLOR_RGB2BGR)):
            raise OSError(f"{p}: cannot write PNG")
        self.first, self.n = self.first or p, self.n + 1

    def close(self) -> dict[str, Any]:
        return {"files": {"first_picture": str(self.first)}} if self.first else {}
