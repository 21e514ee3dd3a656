"""``analyze --db FILE``: the run's events, snapshots and track summaries into the event
database (:mod:`granvid.store`), the same rows ``watch --db`` writes, so ``granvid serve``
shows archive analyses and live cameras side by side.

:class:`EventDB` takes one step per frame (its result's ``concept``, or the result itself):
every event message (:func:`granvid.iot.runner.event_message`, boxes in the source video's
pixels) with the annotated frame as the snapshot of new events; at ``close`` the events still
open are ended at the last frame and the track summaries (:class:`~granvid.outputs.TrackLives`)
stored; :meth:`EventDB.finish` stores the run's ``summary.json``.
"""

from __future__ import annotations

import dataclasses
import secrets
import time
from collections.abc import Callable
from typing import Any

import cv2
import numpy as np

from granvid.io.sources import to_source
from granvid.run import Step

__all__ = ["EventDB"]


class EventDB:
    """See the module docstring. ``store``: an open :class:`granvid.store.EventStore`;
    ``draw(step)``: the annotated frame (RGB) for snapshots; ``lives``: the run's
    :class:`~granvid.outputs.TrackLives` (its tracks are stored at ``close``)."""

    def __init__(
        self,
        store: Any,
        *,
        camera: str,
        source: str,
        command: str = "analyze",
        scale: tuple[float, float] = (1.0, 1.0),
        draw: Callable[[Step], np.ndarray] | None = None,
        lives: Any = None,
        size: tuple[int, int] | None = None,
        fps: float | None = None,
    ) -> None:
        from granvid.iot.sinks import camera_slug

        self.store, self.camera = store, camera_slug(camera)
        self.scale, self.draw, self.lives = scale, draw, lives
        self.run_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{secrets.token_hex(3)}"
        self.events = 0
        self.last: int | None = None
        store.start_run(self.run_id, camera=self.camera, command=command, source=source,
                        size=size, fps=fps)  # fmt: skip

    def write(self, step: Step) -> None:
        from granvid.iot.runner import event_message

        fc = getattr(step.result, "concept", step.result)
        self.last = step.frame.index
        snapshot = None
        for e in fc.events:
            if e.type == "new" and snapshot is None:
                image = self.draw(step) if self.draw is not None else step.frame.image
                ok, buf = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
                snapshot = buf.tobytes() if ok else None
            if e.box is not None:
                e = dataclasses.replace(e, box=to_source(e.box, self.scale))
            m = event_message(e, self.run_id, time.time())
            self.store.event(m, camera=self.camera, run_id=self.run_id,
                             jpeg=snapshot if e.type == "new" else None)  # fmt: skip
            self.events += e.type == "new"

    def close(self) -> dict[str, Any]:
        self.store.end_run(self.run_id, camera=self.camera, at_frame=self.last)
        if self.lives is not None:
            rows = []
            for tid, life in sorted(self.lives.lives.items()):
                cls = max(life["classes"], key=life["classes"].get) if life["classes"] else None
                rows.append(
                    {
                        "track_id": int(tid),
                        "first_frame": life["first"],
                        "last_frame": life["last"],
                        "frames": life["frames"],
                        "class": cls,
                        "mean_k": float(np.mean(life["k"])) if life["k"] else None,
                    }
                )
            self.store.tracks(self.run_id, self.camera, rows)
        return {"files": {"db": str(self.store.path)}, "db_run": self.run_id}

    def finish(self, summary: dict[str, Any]) -> None:
        """Store the run's summary and close the database (:func:`granvid.run.run` calls it
        once the summary is assembled)."""
        try:
            self.store.end_run(self.run_id, camera=self.camera, summary=summary,
                               at_frame=self.last)  # fmt: skip
        finally:
            self.store.close()
