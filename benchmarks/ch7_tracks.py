"""Chapter 7: motion classes and events of *tracked* objects (``ConceptConfig.tracks()``)
against the motion-granule objects (the default), on CDnet highway and the synthetic
sudden-change scenes; the numbers of ``docs/results/ch7.md``, "Objects from tracks".

    .venv/bin/python benchmarks/ch7_tracks.py [--objects motion|tracks] [--tracker nrft]
        [--stable 0.75] [--jitter 2] [--run 3] [--no-bridge] [--only highway|synthetic]

``--objects tracks`` is :meth:`granvid.concept.ConceptConfig.tracks` with the options given
(``--stable 0`` keeps every box shift, ``--run`` is ``reversal_run``); ``--objects motion`` the
default conceptualizer.

Highway (``../shared/data/cdnet_highway_dev``, 240 px): the classes of the objects on
ground-truth vehicles (≥ 30 % of the box, frames 470-900) and elsewhere, and the sudden-change
events over the 900 frames (the sequence has none: every one is false). With tracks, also the
clutter: the book's objects (motion granules) off the vehicles — trees, shadows, fragments —
and the share of them that the tracks leave ``RndMov`` or no classed object (none of the
tracks' classed objects off the vehicles overlaps them at IoU ≥ 0.1 with another class).
Synthetic (seeds 0-7, 150 frames): labelled sudden changes found within ±2 frames of an event's
change frame, and the events' precision, as ``ch7_concept.py`` measures them.

Objects coming and going (``--only lifecycle``; the objects' ``new`` / ``end`` events of
:class:`~granvid.concept.Conceptualizer`, for every tracker in ``--trackers``): the labelled
events are each ground-truth id's first frame (``new``) and last frame (``end``), ignoring the ids
present on the first frame (no ``new``) or on the last (no ``end``) — TUD-Campus (240 px,
MOTChallenge ``gt.txt``) and the synthetic ``appear`` scene (seeds 0-7, an object counted from
the first to the last frame it is at least 25 % visible). An event is right when it has the
labelled event's type, its change frame is within ±5 frames, and its box overlaps the labelled
object's box (the part in view) at the frame the event was raised (IoU ≥ 0.1), one to one.
``new`` events dated within the first 5 frames (objects there from the start) and ``end`` events
the stream's end raises are not counted either way, as the ground truth ignores them.

Compression (``--only compression``): the same frames as image files and as H.264 MP4 (the
project's ``VideoWriter``, libx264 CRF 20) — CDnet highway's 900 JPGs and the demo scene (``make
demo``'s ``occlusion+sudden-change``, seed 0, 150 frames) — and how many of the events agree
within ±2 frames.
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import realdata as R  # noqa: E402
from granvid.concept import CONT_MOV, RND_MOV, SUDD_CHNG, ConceptConfig, Conceptualizer  # noqa: E402


def config(args) -> ConceptConfig:  # noqa: ANN001
    if args.objects == "motion":
        return ConceptConfig(reversal_axis=args.axis)
    return ConceptConfig.tracks(tracker=args.tracker, stable=args.stable, jitter=args.jitter,
                                reversal_run=args.run, reversal_axis=args.axis,
                                sign_tol=args.sign_tol, bridge=not args.no_bridge,
                                speed=args.speed, outlier_boxes=args.outlier_boxes,
                                class_coasted=args.class_coasted,
                                point=args.point, young=args.young)  # fmt: skip


def highway(args) -> dict | None:  # noqa: ANN001
    from granvid.io import open_source
    from granvid.io.groundtruth import CDnetGroundTruth

    root = R.DATA / "cdnet_highway_dev"
    if not (root / "input").is_dir():
        print("CDnet highway not in ../shared/data: skipped", file=sys.stderr)
        return None
    cd = CDnetGroundTruth(root)
    a, b = cd.temporal_roi
    cz = R.primed_from(Conceptualizer(config(args)), root / "input", 240)  # as analyze does
    # the book's objects (motion granules) off the vehicles — trees, shadows, fragments —
    # and whether the tracks make any of them a classed object that is not RndMov
    clutter_cz = Conceptualizer(ConceptConfig()) if args.objects == "tracks" else None
    clutter = collections.Counter()
    stat = {"vehicle": collections.Counter(), "other": collections.Counter()}
    events, n, spent = [], 0, 0.0
    with open_source(root / "input", height=240) as src:
        for f in src:
            n += 1
            fc = cz.update(f)
            spent += fc.seconds
            book = clutter_cz.update(f).objects if clutter_cz is not None else []
            events += [
                e.info["change_frame"]
                for e in fc.events
                if e.type == "new" and e.label == "sudden-change"
            ]
            if not a <= f.index + 1 <= b:
                continue
            m = cv2.resize((cd.labels(f.index + 1) == 255).astype(np.uint8), src.size,
                           interpolation=cv2.INTER_NEAREST)  # fmt: skip

            def on_vehicle(o, m=m):  # noqa: ANN001, ANN202 - ≥ 30 % of its box on vehicles
                rs, cs = o.box.pixel_slices(*src.size)
                sub = m[rs, cs]
                return bool(sub.size and sub.mean() >= 0.3)

            off = []  # the tracks' objects off the vehicles
            for o in fc.objects:
                veh = on_vehicle(o)
                stat["vehicle" if veh else "other"][o.motion_class] += 1
                if not veh and o.motion_class is not None:
                    off.append(o)
            for g in book:
                if on_vehicle(g):
                    continue
                hit = [o.motion_class for o in off if o.box.iou(g.box) >= 0.1]
                clutter["other class" if any(c != RND_MOV for c in hit) else
                        "RndMov or none"] += 1  # fmt: skip
    ms = 1000 * spent / n  # the conceptualizer's own time (its tracker included)
    for k, c in stat.items():
        tot = sum(v for x, v in c.items() if x is not None) or 1
        print(
            f"highway {k}: {tot} classed object-frames, "
            + ", ".join(f"{x} {100 * c[x] / tot:.0f} %" for x in (CONT_MOV, RND_MOV, SUDD_CHNG))
            + f"; {c[None]} coasted (no class)"
        )
    if clutter:
        tot = sum(clutter.values())
        print(f"highway clutter (the motion granules' {tot} object-frames off the vehicles): "
              f"{100 * clutter['RndMov or none'] / tot:.0f} % of them RndMov or no classed "
              "object with tracks (the rest overlap a tracks object off the vehicles, of "
              "another class)")  # fmt: skip
    print(f"highway: {len(events)} sudden-change events in {n} frames "
          f"({1000 * len(events) / n:.1f} per 1000) at {events}; {ms:.1f} ms/frame")  # fmt: skip
    return {"classes": stat, "events": events, "frames": n, "ms": ms}


TOL, IOU_MIN = 5, 0.1


def labelled_lifecycle(per_frame: list[dict[int, tuple]]) -> list[tuple[str, int, dict]]:
    """``(type, frame, boxes)`` of every ``new`` / ``end`` in a ground truth given per frame as
    ``{id: (x, y, w, h)}`` (``boxes``: the object's box per frame); ids on the first frame have
    no ``new``, ids on the last no ``end``."""
    boxes: dict[int, dict[int, tuple]] = {}
    for i, objs in enumerate(per_frame):
        for k, b in objs.items():
            boxes.setdefault(k, {})[i] = b
    n = len(per_frame) - 1
    out = [("new", min(b), b) for b in boxes.values() if min(b) > 0]
    return out + [("end", max(b), b) for b in boxes.values() if max(b) < n]


def lifecycle_events(cz, frames) -> list[tuple[str, int, tuple, int]]:  # noqa: ANN001
    """The conceptualizer's object events ``(type, change frame, box, frame)`` that can be
    scored (``box``: the event's, seen at ``frame``, the one it was raised at); its tracker's
    background primed by the first frames, as ``granvid analyze`` primes it."""
    R.primed(cz, frames)
    out = []
    for f in frames:
        out += [e for e in cz.update(f).events if e.label == "object"]
    out += [e for e in cz.close() if e.label == "object"]
    return [(e.type, e.info["change_frame"], tuple(e.box.as_array()), e.frame) for e in out
            if not (e.type == "new" and e.info["change_frame"] < TOL)
            and e.info["cause"] != "stream ended"]  # fmt: skip


def match_lifecycle(pred, lab) -> tuple[int, int, int]:  # noqa: ANN001
    """(labelled events found, labelled events, events predicted): one to one, nearest frame
    first, same type, ±``TOL`` frames, the event's box overlapping (IoU ≥ ``IOU_MIN``) the
    labelled object's box at the frame the event was raised (or its nearest frame in view)."""
    from granvid.types import iou_matrix

    pairs = []
    for i, (ti, fi, boxes) in enumerate(lab):
        for j, (tj, fj, bj, at) in enumerate(pred):
            if ti == tj and abs(fi - fj) <= TOL:
                bi = boxes[min(boxes, key=lambda f: abs(f - at))]
                if iou_matrix(np.array([bi], float), np.array([bj], float))[0, 0] >= IOU_MIN:
                    pairs.append((abs(fi - fj), i, j))
    used_i, used_j = set(), set()
    for _, i, j in sorted(pairs):
        if i not in used_i and j not in used_j:
            used_i.add(i)
            used_j.add(j)
    return len(used_i), len(lab), len(pred)


def _in_view(b, size) -> tuple:  # noqa: ANN001
    """A box ``(x, y, w, h)`` clipped to the frame (``size`` W, H): the trackers see only
    that part, the ground truth's boxes may extend past the edge."""
    x0, y0 = max(b[0], 0.0), max(b[1], 0.0)
    x1, y1 = min(b[0] + b[2], size[0]), min(b[1] + b[3], size[1])
    return (x0, y0, max(x1 - x0, 0.0), max(y1 - y0, 0.0))


def lifecycle(args) -> dict:  # noqa: ANN001
    from granvid.synth import make_scene
    from granvid.types import Frame

    seq = R.tud(240)
    res = {}
    for tr in args.trackers.split(","):
        cfg = ConceptConfig.tracks(tracker=tr)
        row = {}
        if seq is not None:
            per_frame = []
            for i in range(len(seq.frames)):
                g = seq.gt_at(i)
                per_frame.append({} if g is None else {
                    k: _in_view(b, seq.size) for k, b in zip(g[0], g[1])})  # fmt: skip
            row["TUD-Campus"] = match_lifecycle(
                lifecycle_events(Conceptualizer(cfg), seq.frames), labelled_lifecycle(per_frame)
            )
        found = total = predicted = 0
        for seed in range(8):
            sc = make_scene("appear", frames=150, seed=seed)
            frames, per_frame = [], []
            for t in range(150):
                frames.append(Frame(t, t / 15, sc.render(t)[0]))
                per_frame.append({r["id"]: _in_view(r["amodal"], (320, 240))
                                  for r in sc.records[t] if r["visibility"] >= 0.25})  # fmt: skip
            a, b, c = match_lifecycle(
                lifecycle_events(Conceptualizer(cfg), frames), labelled_lifecycle(per_frame)
            )
            found, total, predicted = found + a, total + b, predicted + c
        row["appear"] = (found, total, predicted)
        res[tr] = row
        print(
            f"{tr}: "
            + "; ".join(
                f"{k} found {a}/{b} (recall {a / b if b else float('nan'):.2f}), precision "
                f"{a / c if c else float('nan'):.2f} ({c} events)"
                for k, (a, b, c) in row.items()
            )
        )
    return res


def _events_of(source, cfg, height) -> dict[str, list[int]]:  # noqa: ANN001
    """Per ``label type`` (``sudden-change new``, ``object new``, ``object end``), the change
    frames of a conceptualizer's events over a source."""
    from granvid.io import open_source

    cz, out = R.primed_from(Conceptualizer(cfg), source, height), collections.defaultdict(list)
    with open_source(source, height=height) as src:
        for f in src:
            for e in cz.update(f).events:
                out[f"{e.label} {e.type}"].append(int(e.info["change_frame"]))
    for e in cz.close():
        if e.info.get("cause") != "stream ended":
            out[f"{e.label} {e.type}"].append(int(e.info["change_frame"]))
    return {k: sorted(v) for k, v in out.items() if k != "sudden-change end"
            and k != "sudden-change update"}  # fmt: skip


def agreement(a: list[int], b: list[int], tol: int = 2) -> int:
    """Events of ``a`` with one of ``b`` within ``tol`` frames, one to one."""
    left, n = sorted(b), 0
    for f in sorted(a):
        near = [g for g in left if abs(g - f) <= tol]
        if near:
            left.remove(min(near, key=lambda g: abs(g - f)))
            n += 1
    return n


def compression(args) -> dict:  # noqa: ANN001
    """The same frames as the JPG / PNG files and as H.264 MP4 (``VideoWriter``: libx264, CRF
    20, what ``granvid synth --save-video`` and every annotated video use): the events of each
    and how many agree within ±2 frames."""
    import tempfile

    from granvid.io import open_source
    from granvid.io.writers import VideoWriter
    from granvid.synth import make_scene

    cfg = config(args)
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        sources = {}
        root = R.DATA / "cdnet_highway_dev" / "input"
        if root.is_dir():
            sources["highway"] = root
        make_scene("occlusion+sudden-change", frames=150, seed=0).write(Path(tmp) / "demo")
        sources["demo"] = Path(tmp) / "demo"  # the scene of make demo
        for name, folder in sources.items():
            mp4 = Path(tmp) / f"{name}.mp4"
            with open_source(folder) as src:
                w = VideoWriter(mp4, src.fps or 15.0, src.size)
                for f in src:
                    w.write(f.image)
                w.close()
            a, b = _events_of(folder, cfg, 240), _events_of(mp4, cfg, 240)
            res[name] = {}
            for k in sorted(set(a) | set(b)):
                x, y = a.get(k, []), b.get(k, [])
                res[name][k] = (x, y, agreement(x, y))
                print(f"{name} {k}: images {x}, MP4 {y}; {agreement(x, y)} agree within ±2")
    return res


def synthetic(args) -> dict:  # noqa: ANN001
    from ch7_concept import sudden

    res = sudden(config(args))
    for sc, (tp, n, good, m) in res.items():
        prec = f"{good / m:.2f}" if m else "–"
        print(f"{sc}: found {tp}/{n}, precision {prec} ({m} events)")
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", choices=("motion", "tracks"), default="tracks")
    ap.add_argument("--tracker", default="nrft")
    ap.add_argument("--stable", type=float, default=0.75)
    ap.add_argument("--jitter", type=float, default=2.0)
    ap.add_argument("--run", type=int, default=3)
    ap.add_argument("--axis", choices=("median", "sum"), default="median",
                    help="reversal_axis")  # fmt: skip
    ap.add_argument("--sign-tol", type=float, default=1.0, help="sign_tol (tracks)")
    ap.add_argument("--no-bridge", action="store_true",
                    help="bridge=False (tracks: keep the boxes a track coasted on)")  # fmt: skip
    ap.add_argument("--speed", choices=("axis", "manhattan"), default="axis",
                    help="track speed: along its larger axis or Manhattan")  # fmt: skip
    ap.add_argument(
        "--outlier-boxes",
        type=int,
        default=1,
        choices=(0, 1),
        help="outlier_boxes (tracks): 1 the default, 0 Algorithm 6 alone",
    )
    ap.add_argument(
        "--class-coasted",
        action="store_true",
        help="class the coasted tracks' predicted boxes too (the reading before)",
    )
    ap.add_argument("--point", choices=("centre", "free"), default="free",
                    help="point (tracks): the box's free sides or its centre")  # fmt: skip
    ap.add_argument("--young", choices=("wait", "shorter"), default="wait",
                    help="young (tracks): no class until the spacing's history, or a shorter "
                    "spacing")  # fmt: skip
    ap.add_argument("--only", choices=("highway", "synthetic", "lifecycle", "compression"))
    ap.add_argument("--trackers", default="nrft,granular-norfair,mog2-norfair,hog-norfair",
                    help="comma-separated, for --only lifecycle")  # fmt: skip
    args = ap.parse_args()
    what = "motion granules (the default)" if args.objects == "motion" else (
        f"tracks of {args.tracker}, stable {args.stable}, jitter {args.jitter}, reversal run "
        f"{args.run}")  # fmt: skip
    if args.only == "lifecycle":
        lifecycle(args)
        return 0
    if args.only == "compression":
        print(f"# objects: {what}")
        compression(args)
        return 0
    print(f"# objects: {what}")
    if args.only != "synthetic":
        highway(args)
    if args.only != "highway":
        synthetic(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
