"""The dashboard's web application (FastAPI): a JSON API under ``/api/`` and a small static
front-end (``static/``: one HTML page, one script, one style sheet; nothing is built or
downloaded).

API (every answer JSON unless an image; an unknown camera, event or frame is a 404 whose
``detail`` names it; a database that cannot be read is a 503 with its one-line reason):

* ``GET /api/health`` — ``{"ok": true, "db": ..., "results": ..., "schema": N}``;
* ``GET /api/cameras`` — the cameras: name, source, status (online/offline), size, the frame
  number and objects (id, class, ME, box) of the latest live frame, events so far;
* ``GET /api/cameras/{name}``, ``/api/cameras/{name}/latest.jpg`` (the latest annotated frame),
  ``/api/cameras/{name}/stream.mjpeg`` (the same as a live MJPEG stream, for a browser tab or
  VLC);
* ``GET /api/events?camera=&label=&class=&after=&before=&updated_after=&limit=`` — events,
  newest first (times are Unix seconds);
* ``GET /api/events/{id}`` (with its ``frame_ids``: the snapshot and clip frames),
  ``/api/events/{id}/snapshot.jpg``, ``GET /api/frames/{frame_id}.jpg``;
* ``GET /api/runs`` — the ``watch`` / ``analyze`` runs with their summaries;
* ``GET /api/results`` — with ``--results DIR``: every result folder under it (its
  ``summary.json`` headline numbers and files, a link to its ``report.html``) and the rows of
  its ``batch.csv``; the folder itself is served read-only under ``/results/``.

With a ``token`` every request needs it: ``Authorization: Bearer TOKEN``, or ``?token=TOKEN``
once (the answer sets a cookie, so the page, its images and links work after that).
"""

from __future__ import annotations

import asyncio
import csv
import json
import secrets
import sqlite3
import time
from importlib import resources
from pathlib import Path
from typing import Any

from granvid.store import SCHEMA_VERSION, EventStore, StoreError

__all__ = ["create_app", "find_results"]

COOKIE = "granvid_token"
#: frames per second of the MJPEG stream (the live frame is refreshed about this often)
MJPEG_FPS = 5.0
_HEADLINE = ("command", "source", "frames", "tracks", "events", "MOTA", "IDF1", "HOTA", "fps",
             "seconds", "method")  # fmt: skip


def find_results(root: Path, *, depth: int = 2) -> list[dict[str, Any]]:
    """Every folder at most ``depth`` levels under ``root`` with a ``summary.json``: its path
    (relative to ``root``), headline numbers, whether it has a report, and its files."""
    out = []
    pattern = ["summary.json", *("*/" * k + "summary.json" for k in range(1, depth + 1))]
    seen = set()
    for pat in pattern:
        for f in sorted(root.glob(pat)):
            folder = f.parent
            if folder in seen:
                continue
            seen.add(folder)
            try:
                s = json.loads(f.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue  # a summary being written, or not one of ours
            if not isinstance(s, dict):
                continue
            rel = folder.relative_to(root).as_posix()
            rel = "" if rel == "." else rel
            out.append({
                "folder": rel or ".",
                **{k: s[k] for k in _HEADLINE if k in s},
                "report": f"{rel}/report.html".lstrip("/") if (folder / "report.html").is_file()
                else None,
                "files": sorted((s.get("files") or {}).keys())
                if isinstance(s.get("files"), dict) else [],
            })  # fmt: skip
    return out


def _batch_rows(root: Path) -> list[dict[str, str]]:
    f = root / "batch.csv"
    if not f.is_file():
        return []
    try:
        with f.open(newline="", encoding="utf-8") as fh:
            return list(csv.DictReader(fh))
    except (OSError, csv.Error):
        return []


def create_app(
    db: str | Path | None = None,
    results: str | Path | None = None,
    *,
    token: str | None = None,
) -> Any:
    """The FastAPI application serving ``db`` (an event database, opened read-only) and
    ``results`` (a folder of result folders). Needs the ``serve`` extra."""
    try:
        from fastapi import FastAPI, HTTPException, Query, Request
        from fastapi.responses import FileResponse, JSONResponse, Response, StreamingResponse
        from fastapi.staticfiles import StaticFiles
    except ImportError as e:  # pragma: no cover - the serve extra is missing
        from granvid.errors import DependencyError

        raise DependencyError(
            "granvid serve needs FastAPI and uvicorn: pip install 'granvid[serve]'"
        ) from e

    store = EventStore(db, readonly=True) if db is not None else None
    root = Path(results).resolve() if results is not None else None
    static = resources.files("granvid.serve") / "static"
    app = FastAPI(title="granvid", version=str(SCHEMA_VERSION), docs_url="/api/docs",
                  redoc_url=None, openapi_url="/api/openapi.json")  # fmt: skip
    app.state.store = store

    def need_store() -> EventStore:
        if store is None:
            raise HTTPException(404, "no event database is served (granvid serve --db FILE)")
        return store

    @app.exception_handler(StoreError)
    async def store_error(request: Request, exc: StoreError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=503)

    @app.exception_handler(sqlite3.Error)
    async def sqlite_error(request: Request, exc: sqlite3.Error) -> JSONResponse:
        where = store.path if store is not None else "the event database"
        return JSONResponse({"detail": f"{where}: cannot be read: {exc}"}, status_code=503)

    @app.middleware("http")
    async def guard(request: Request, call_next: Any) -> Any:
        if token is None:
            return await call_next(request)
        given = request.query_params.get("token") or request.cookies.get(COOKIE) or ""
        auth = request.headers.get("authorization", "")
        if auth.lower().startswith("bearer "):
            given = auth[7:].strip()
        if not secrets.compare_digest(given.encode(), token.encode()):
            return JSONResponse({"detail": "a token is needed (?token=... or Authorization: "
                                 "Bearer ...)"}, status_code=401)  # fmt: skip
        response = await call_next(request)
        if request.query_params.get("token"):
            response.set_cookie(COOKIE, token, httponly=True, samesite="strict")
        return response

    def jpeg(data: bytes | None, what: str) -> Response:
        if data is None:
            raise HTTPException(404, f"no picture of {what} yet")
        return Response(data, media_type="image/jpeg", headers={"Cache-Control": "no-store"})

    @app.get("/", include_in_schema=False)
    def index() -> Any:
        return FileResponse(str(static / "index.html"), headers={"Cache-Control": "no-store"})

    @app.get("/api/health")
    def health() -> dict[str, Any]:
        return {"ok": True, "db": None if store is None else str(store.path),
                "results": None if root is None else str(root), "schema": SCHEMA_VERSION,
                "time": time.time()}  # fmt: skip

    @app.get("/api/cameras")
    def cameras() -> list[dict[str, Any]]:
        return need_store().cameras() if store is not None else []

    def camera(name: str) -> dict[str, Any]:
        for c in need_store().cameras():
            if c["name"] == name:
                return c
        raise HTTPException(404, f"no camera {name!r}")

    @app.get("/api/cameras/{name}")
    def camera_info(name: str) -> dict[str, Any]:
        return camera(name)

    @app.get("/api/cameras/{name}/latest.jpg")
    def camera_latest(name: str) -> Response:
        got = need_store().camera_jpeg(name)
        if got is None:
            raise HTTPException(404, f"no camera {name!r}")
        return jpeg(got[0], f"camera {name!r}")

    @app.get("/api/cameras/{name}/stream.mjpeg")
    def camera_stream(name: str) -> StreamingResponse:
        s = need_store()
        if s.camera_jpeg(name) is None:
            raise HTTPException(404, f"no camera {name!r}")

        async def parts():  # noqa: ANN202 - an async generator of multipart chunks
            # async: a viewer holds no worker thread while it waits for the next frame
            from starlette.concurrency import run_in_threadpool

            last = None
            while True:
                got = await run_in_threadpool(s.camera_jpeg, name)
                if got is None:
                    return
                data, when = got
                if data is not None and when != last:
                    last = when
                    yield (b"--frame\r\nContent-Type: image/jpeg\r\nContent-Length: "
                           + str(len(data)).encode() + b"\r\n\r\n" + data + b"\r\n")  # fmt: skip
                await asyncio.sleep(1.0 / MJPEG_FPS)

        return StreamingResponse(parts(), media_type="multipart/x-mixed-replace; boundary=frame")

    @app.get("/api/events")
    def events(
        camera: str | None = None,
        label: str | None = None,
        cls: str | None = Query(None, alias="class"),
        after: float | None = None,
        before: float | None = None,
        updated_after: float | None = None,
        limit: int = Query(100, ge=1, le=10_000),
    ) -> list[dict[str, Any]]:
        if store is None:
            return []
        return store.events(camera=camera, label=label, cls=cls, after=after, before=before,
                            updated_after=updated_after, limit=limit)  # fmt: skip

    @app.get("/api/events/{event_id}")
    def event(event_id: str) -> dict[str, Any]:
        e = need_store().event_by_id(event_id)
        if e is None:
            raise HTTPException(404, f"no event {event_id!r}")
        return e

    @app.get("/api/events/{event_id}/snapshot.jpg")
    def event_snapshot(event_id: str) -> Response:
        s = need_store()
        if s.event_by_id(event_id) is None:
            raise HTTPException(404, f"no event {event_id!r}")
        return jpeg(s.snapshot(event_id), f"event {event_id!r}")

    @app.get("/api/frames/{frame_id}.jpg")
    def frame(frame_id: int) -> Response:
        data = need_store().frame_jpeg(frame_id)
        if data is None:
            raise HTTPException(404, f"no frame {frame_id}")
        return jpeg(data, f"frame {frame_id}")

    @app.get("/api/runs")
    def runs(limit: int = Query(100, ge=1, le=10_000)) -> list[dict[str, Any]]:
        return [] if store is None else store.runs(limit)

    @app.get("/api/results")
    def results_list() -> dict[str, Any]:
        if root is None:
            return {"root": None, "results": [], "batch": []}
        return {"root": str(root), "results": find_results(root), "batch": _batch_rows(root)}

    app.mount("/static", StaticFiles(directory=str(static)), name="static")
    if root is not None:
        app.mount("/results", StaticFiles(directory=str(root), html=True), name="results")
    return app
