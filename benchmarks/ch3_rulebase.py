"""Chapter 3: PRB, NGrRB, RU and NRBFG on the synthetic scenes and the real dev sequences.

    .venv/bin/python benchmarks/ch3_rulebase.py [--seeds 0,1,2,3] [--real-only | --synthetic-only]
        [--scenes single,appear] [--methods "ngrrb nrbfg nrbfg:update=ranges"]

Per variant (built by name through :mod:`granvid.track.registry`, as ``granvid track --method
M`` builds it, with its defaults): CLEAR MOT accuracy and identity F1 at IoU 0.5, the book's
CD (here: the mean distance in px between the centres of ground-truth and track boxes matched
at IoU ≥ 0.5), the rule base's mean coverage, its updates after the first learning, ms/frame
on one thread and that cost as a multiple of OpenCV MOG2's on the same frames in the same run.
Synthetic scenes: 150 frames at 320×240, amodal ground truth, jittering distractors ignored.
Real sequences (``realdata``, 240 px): TUD-Campus, CDnet highway dev with its derived MOT ground
truth, OTB Crossing's one walker (found share, mean IoU); NRFT and the baselines of
``ch4_real.py`` in the same table. The book's Tables 3.3-3.4 are printed beside.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import realdata as R
from ch4_tracking import _synthetic_gt
from granvid.bench import mog2_ms, single_thread
from granvid.commands._common import parse_params
from granvid.metrics.mot import MOTAccumulator
from granvid.synth import make_scene
from granvid.track.registry import RULE_BASES, make_tracker, param_defaults
from granvid.types import Frame, iou_matrix

SCENES = ("single", "appear", "stop-go", "occlusion", "overlap", "multi", "sudden-change")
BASELINES = ("nrft", "mog2-norfair", "granular-norfair")


def _make(spec: str):
    """A tracker from ``NAME`` or ``NAME:KEY=VALUE,...`` (``nrbfg:update=ranges``): the
    registry's method with those parameters, as ``granvid track --method NAME --param``."""
    name, _, kv = spec.partition(":")
    params = parse_params(param_defaults(name), filter(None, kv.split(",")))
    return make_tracker(name, params=params)


def run(method: str, frames: list[Frame], gt_at) -> dict:
    """One tracker over the frames: its measures (module docstring)."""
    tr = _make(method)
    acc, cd, cover = MOTAccumulator(), [], []
    t0 = time.perf_counter()
    for f in frames:
        ts = tr.update(f)
        g = gt_at(f.index)
        if g is None:
            continue
        ids, boxes = g
        tb = np.array([t.box.as_array() for t in ts]).reshape(-1, 4)
        acc.update(ids, boxes, [t.id for t in ts], tb)
        if len(boxes) and len(tb):
            iou = iou_matrix(np.asarray(boxes, float), tb)
            for i, j in enumerate(iou.argmax(axis=1)):
                if iou[i, j] >= 0.5:
                    a, b = np.asarray(boxes[i], float), tb[j]
                    cd.append(float(np.hypot(*((a[:2] + a[2:] / 2) - (b[:2] + b[2:] / 2)))))
        if len(boxes):
            cover.append((np.asarray(boxes[0], float), [t.id for t in ts], tb))
    ms = 1000 * (time.perf_counter() - t0) / len(frames)
    m = acc.summary()
    out = {"MOTA": m["MOTA"], "IDF1": m["IDF1"], "CD": float(np.mean(cd)) if cd else np.nan,
           "ms": ms, "cover": cover}  # fmt: skip
    if hasattr(tr, "updates"):
        cov = [r["coverage"] for r in tr.log if "coverage" in r]
        out["coverage"] = float(np.mean(cov)) if cov else np.nan
        out["updates"] = tr.updates
    return out


def _row(name: str, r: dict, mog: float, crossing: bool = False) -> str:
    head = (f"{R.covering(r['cover'])['found']:.3f} | {R.covering(r['cover'])['iou']:.3f}"
            if crossing else f"{r['MOTA']:.3f} | {r['IDF1']:.3f} | {r['CD']:.1f}")  # fmt: skip
    cov = f"{100 * r['coverage']:.1f}" if "coverage" in r else "—"
    upd = str(r["updates"]) if "updates" in r else "—"
    return f"| {name} | {head} | {cov} | {upd} | {r['ms']:.1f} | {r['ms'] / mog:.2f} |"


def synthetic(seeds: list[int], methods: tuple[str, ...] = RULE_BASES, scenes=SCENES) -> None:
    print("\n| scene / seed | method | MOTA | IDF1 | CD px | coverage % | updates | ms/frame "
          "| × MOG2 |")  # fmt: skip
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    means: dict[str, list] = {m: [] for m in methods}
    for sc in scenes:
        for seed in seeds:
            s = make_scene(sc, frames=150, seed=seed)
            frames = [Frame(t, t / 15, s.render(t)[0]) for t in range(150)]
            gt = _synthetic_gt(s)
            with single_thread():
                mog = mog2_ms([f.image for f in frames])
                for m in methods:
                    r = run(m, frames, gt)
                    means[m].append((r["MOTA"], r["IDF1"], r["ms"] / mog, r.get("coverage")))
                    print(_row(f"{sc} / {seed} | {m}", r, mog), flush=True)
    print("\n| method | mean MOTA | mean IDF1 | mean × MOG2 | mean coverage % |")
    print("|---|---:|---:|---:|---:|")
    for m, v in means.items():
        a = np.array([x[:3] for x in v])
        cov = np.mean([x[3] for x in v])
        print(f"| {m} | {a[:, 0].mean():.3f} | {a[:, 1].mean():.3f} | {a[:, 2].mean():.2f} "
              f"| {100 * cov:.1f} |")  # fmt: skip


def real(methods: tuple[str, ...] = (*RULE_BASES, *BASELINES)) -> None:
    for name, load in (("TUD-Campus", R.tud), ("CDnet highway", R.cdnet),
                       ("OTB Crossing", R.crossing)):  # fmt: skip
        seq = load(240)
        if seq is None:
            print(f"\n{name}: not in ../shared/data, skipped")
            continue
        crossing = name == "OTB Crossing"
        cols = "found | mean IoU" if crossing else "MOTA | IDF1 | CD px"
        print(f"\n{name} at {seq.size[0]}x{seq.size[1]} ({len(seq.frames)} frames)")
        print(f"| method | {cols} | coverage % | updates | ms/frame | × MOG2 |")
        print("|---|" + "---:|" * (cols.count("|") + 5))
        with single_thread():
            mog = mog2_ms([f.image for f in seq.frames])
            for m in methods:
                print(_row(m, run(m, seq.frames, seq.gt_at), mog, crossing), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1", help="synthetic seeds, comma separated")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--real-only", action="store_true")
    g.add_argument("--synthetic-only", action="store_true")
    ap.add_argument("--methods", help="NAME or NAME:KEY=VALUE,... specs, space separated "
                    "(default: the four variants, and the baselines on real video)")  # fmt: skip
    ap.add_argument("--scenes", default=",".join(SCENES), help="synthetic scenes, comma separated")
    args = ap.parse_args()
    from book_tables import TABLES

    for t in TABLES:
        if t.id in ("3.3", "3.4"):
            print(f"Book Table {t.id} ({t.title}):\n{t.book}\n")
    methods = tuple(args.methods.split()) if args.methods else None
    if not args.real_only:
        synthetic([int(v) for v in args.seeds.split(",")], methods or RULE_BASES,
                  args.scenes.split(","))  # fmt: skip
    if not args.synthetic_only:
        real(methods or (*RULE_BASES, *BASELINES))


if __name__ == "__main__":
    main()
