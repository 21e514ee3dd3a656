"""Chapter 7: video conceptualization — the numbers and figures of docs/results/ch7.md.

    .venv/bin/python benchmarks/ch7_concept.py

1. Synthetic sudden changes (book Table 7.3 style): over seeds 0-7 of the ``sudden-change``,
   ``stop-go`` and ``occlusion+sudden-change`` scenes, labelled changes found within ±2 frames
   and the precision of the events raised, for the default configuration and for Algorithm 6
   alone (no reversal rule, no static↔moving test, literal ME).
2. Moving patterns (book Table 7.1): the classes given to the walker and to the jittering
   distractors of ``random-motion``.
3. CDnet highway (``../shared/data/cdnet_highway_dev``, 240 px): classes of the objects that lie
   on ground-truth vehicles (≥ 30 % of their box) and of the rest, events, highlight share
   (Table 7.4 style), time per frame, and the ME timeline plot.
4. Table 7.6 analogue and live timing: a synthetic file fed to the live runner at 30 frames/s
   (15 fps replayed at 2x); its event frames against the offline run; drops, CPU share,
   latencies.
"""

from __future__ import annotations

import collections
import json
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

import realdata as R  # noqa: E402
from granvid.concept import CONT_MOV, RND_MOV, Conceptualizer  # noqa: E402
from granvid.synth import make_scene  # noqa: E402
from granvid.types import Box, Frame  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
OUT = Path(__file__).resolve().parents[1] / "docs" / "results"
LITERAL = {"reversals": False, "consistent": False, "rel_tol": 0.0, "sc_deadzone": 0.0}


def sudden(config) -> dict[str, tuple[int, int, int, int]]:  # noqa: ANN001
    """Per scene, over seeds 0-7: (labelled changes found within ±2 frames of an event's change
    frame, labelled changes, events near a labelled change, events). ``config``: a
    ``ConceptConfig`` or its overrides."""
    from granvid.concept import ConceptConfig

    res = {}
    for sc in ("sudden-change", "stop-go", "occlusion+sudden-change"):
        tp = n = good = m = 0
        for seed in range(8):
            s = make_scene(sc, frames=150, seed=seed)
            cz = Conceptualizer(config) if isinstance(config, ConceptConfig) else (
                Conceptualizer(**config))  # fmt: skip
            frames = [Frame(t, t / 15, s.render(t)[0]) for t in range(150)]
            R.primed(cz, frames)  # as granvid analyze / conceptualize start on a file
            found = []
            for f in frames:
                fc = cz.update(f)
                found += [
                    e.info["change_frame"]
                    for e in fc.events
                    if e.type == "new" and e.label == "sudden-change"
                ]
            lab = [e["frame"] for e in s.sudden_events]
            tp += sum(any(abs(g - f) <= 2 for g in found) for f in lab)
            good += sum(any(abs(g - f) <= 2 for f in lab) for g in found)
            n, m = n + len(lab), m + len(found)
        res[sc] = (tp, n, good, m)
    return res


def patterns() -> dict[str, collections.Counter]:
    out = {"walker": collections.Counter(), "distractor": collections.Counter()}
    me = {"walker": [], "distractor": []}
    for seed in range(4):
        s = make_scene("random-motion", frames=150, seed=seed)
        cz = Conceptualizer()
        for t in range(150):
            for o in cz.update(Frame(t, t / 15, s.render(t)[0])).objects:
                best, bi = None, 0.1
                for r in s.records[t]:
                    if r["visible"] is not None and o.box.iou(Box(*r["visible"])) > bi:
                        best, bi = r["kind"], o.box.iou(Box(*r["visible"]))
                if best:
                    k = "walker" if best == "person" else "distractor"
                    out[k][o.motion_class] += 1
                    me[k].append(o.motion_entropy)
    return out, {k: float(np.median(v)) for k, v in me.items()}


def highway() -> dict:
    from granvid.io import open_source
    from granvid.io.groundtruth import CDnetGroundTruth
    from granvid.outputs import ConceptFiles

    root = DATA / "cdnet_highway_dev"
    cd = CDnetGroundTruth(root)
    a, b = cd.temporal_roi
    cz = Conceptualizer()
    stat = {"vehicle": collections.Counter(), "other": collections.Counter()}
    with tempfile.TemporaryDirectory() as tmp:
        rec = ConceptFiles(tmp, highlight_jpegs=False)
        with open_source(root / "input", height=240) as src:
            for f in src:
                fc = cz.update(f)
                rec.add(f, fc)
                if not a <= f.index + 1 <= b or not fc.objects:
                    continue
                m = cv2.resize(
                    (cd.labels(f.index + 1) == 255).astype(np.uint8), src.size,
                    interpolation=cv2.INTER_NEAREST,
                )  # fmt: skip
                for o in fc.objects:
                    rs, cs = o.box.pixel_slices(*src.size)
                    sub = m[rs, cs]
                    kind = "vehicle" if sub.size and sub.mean() >= 0.3 else "other"
                    stat[kind][o.motion_class] += 1
        rec.close()
        summ = rec.summary()
        ms = 1000 * rec.seconds / rec.n
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fr = [t[0] for t in rec.timeline]
        me = [t[1] for t in rec.timeline]
        fig, ax = plt.subplots(figsize=(10, 2.6))
        ax.plot(fr, me, lw=0.8, color="#444")
        ax.axhline(0.9, color="#2a6", ls="--", lw=0.8)
        ax.axhline(0.2, color="#c33", ls=":", lw=0.8)
        for e in summ["event_frames"]:
            ax.axvline(e, color="#2a6", alpha=0.4, lw=2)
        ax.set_xlabel("frame")
        ax.set_ylabel("max ME")
        ax.set_title("CDnet highway: largest motion entropy per frame (events green)", fontsize=9)
        fig.tight_layout()
        fig.savefig(OUT / "ch7_highway_me.png", dpi=100)
        plt.close(fig)
    return {"classes": stat, **summ, "frames": rec.n, "ms": ms}


def live() -> dict:
    from granvid.io import open_source
    from granvid.iot import LiveRunner, WatchConfig
    from granvid.synth.overlay import write_videos

    with tempfile.TemporaryDirectory() as tmp:
        # a 15 fps scene replayed at 2x: frames arrive at 30 fps (a 30 fps scene of the same
        # motion would halve every displacement to the 1-pixel noise level)
        s = make_scene("sudden-change", frames=150, seed=0)
        s.write(Path(tmp) / "s")
        write_videos(s, Path(tmp) / "s")
        video = Path(tmp) / "s" / "video.mp4"
        cz = Conceptualizer()
        offline = []
        with open_source(video) as src:
            for f in src:
                offline += [e.info["change_frame"] for e in cz.update(f).events if e.type == "new"]
        res = LiveRunner(WatchConfig(str(video), speed=2.0)).run()
    return {"offline": offline, **res}


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    print("## 1. sudden changes, seeds 0-7 (found within ±2 / labelled; precision)\n")
    print("| scene | default: found | default: precision | Algorithm 6 literal: found | "
          "literal: precision |\n|---|---:|---:|---:|---:|")  # fmt: skip
    d, lit = sudden({}), sudden(LITERAL)
    for sc in d:
        tp, n, g, m = d[sc]
        tp2, n2, g2, m2 = lit[sc]
        p = f"{g / m:.2f}" if m else "–"
        p2 = f"{g2 / m2:.2f}" if m2 else "–"
        print(f"| {sc} | {tp}/{n} | {p} ({m} events) | {tp2}/{n2} | {p2} ({m2} events) |")
    print("\n## 2. moving patterns on random-motion, seeds 0-3\n")
    pat, med = patterns()
    for k, c in pat.items():
        tot = sum(c.values())
        shares = ", ".join(f"{cls} {100 * c[cls] / tot:.0f} %" for cls in sorted(c))
        print(f"* {k}: {tot} observations — {shares}; median ME {med[k]:.2f}")
    if (DATA / "cdnet_highway_dev").is_dir():
        print("\n## 3. CDnet highway\n")
        h = highway()
        for k, c in h["classes"].items():
            tot = sum(c.values()) or 1
            print(f"* {k}: " + ", ".join(f"{cls} {c[cls]} ({100 * c[cls] / tot:.0f} %)"
                                          for cls in (CONT_MOV, RND_MOV, "SuddChng")))  # fmt: skip
        print(
            f"* {h['frames']} frames, {h['events']} events at {h['event_frames']}, "
            f"{h['highlights']} highlight frames, {100 * h['reduction']:.1f} % need no "
            f"further processing; {h['ms']:.2f} ms/frame"
        )
    else:
        print("\n(CDnet highway not found: section 3 skipped)", file=sys.stderr)
    print("\n## 4. live replay at 30 frames/s vs offline\n")
    r = live()
    print(json.dumps({k: v for k, v in r.items() if k != "error"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
