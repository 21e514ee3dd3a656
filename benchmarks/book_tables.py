"""The book's tables beside ours: regenerates the generated section of every results page.

    make tables                                        # every table, every page (slow: minutes)
    .venv/bin/python benchmarks/book_tables.py --only 3.4,5.1   # some tables, in place

For every table and figure experiment of chapters 1-7 whose numbers survive in
``../shared/seed/book.txt``, the page of its chapter (``docs/results/chN.md``) gets, between the
markers ``<!-- book-tables:begin -->`` and ``<!-- book-tables:end -->`` (appended when a page
has none), the book's numbers with the book's sequences named, ours on the data we have, the
command that reproduces them, and a sentence on what agrees and what does not. That sentence
is computed from the numbers, so it stays true when they change. The book's sequences (PETS,
OTCBVS, the authors' Kinect hand movements, …) are not available: each table says which of
ours stands in for them and why.

Ours run every method as ``granvid track --method M`` builds it (its defaults, through
:mod:`granvid.track.registry`), on one thread, with ground truth at IoU 0.5, on the boxes its
track file holds (NRFT's confirmed tracks from the first frame they were seen, ``--backfill``):

* synthetic scenes: 150 frames, 320×240, seed 1, amodal boxes, jittering distractors not
  scored (``granvid synth OUT --scenario S --seed 1``);
* TUD-Campus (MOTChallenge ground truth), CDnet highway dev (the MOT ground truth derived from
  its masks, ``realdata.py``; frames 470-900), OTB Crossing (one walker), at 240 px.

Times are ms per frame and, beside them, the multiple of OpenCV MOG2's cost on the same frames
in the same run (the book's are MATLAB seconds per frame on its machine).
"""

from __future__ import annotations

import argparse
import functools
import re
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import realdata as R  # noqa: E402
from ch4_tracking import _synthetic_gt  # noqa: E402
from granvid.bench import mog2_ms, single_thread  # noqa: E402
from granvid.metrics.mot import MOTAccumulator  # noqa: E402
from granvid.metrics.tracking import corner_rmse  # noqa: E402
from granvid.outputs.tracks import TrackBoxes  # noqa: E402
from granvid.synth import make_scene  # noqa: E402
from granvid.track.registry import backfills, make_tracker  # noqa: E402
from granvid.types import Frame, iou_matrix  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAGES = ROOT / "docs" / "results"
BEGIN, END = "<!-- book-tables:begin -->", "<!-- book-tables:end -->"
COMMAND = ".venv/bin/python benchmarks/book_tables.py --only {id}"


# -- our sequences and one run of a method over one ---------------------------------------------
@dataclass
class Seq:
    name: str
    frames: list[Frame]
    gt_at: Callable
    mog_ms: float


SYNTHETIC = ("single", "appear", "stop-go", "occlusion", "overlap", "multi", "sudden-change")
REAL = {"TUD-Campus": R.tud, "CDnet highway": R.cdnet, "OTB Crossing": R.crossing}


@functools.cache
def sequence(name: str) -> Seq | None:
    """A synthetic scene (seed 1) by its name, or a real dev sequence at 240 px (``None`` when
    ``../shared/data`` lacks it)."""
    if name in REAL:
        s = REAL[name](240)
        if s is None:
            return None
        frames, gt_at = s.frames, s.gt_at
    else:
        sc = make_scene(name, frames=150, seed=1)
        frames = [Frame(t, t / 15, sc.render(t)[0]) for t in range(150)]
        gt_at = _synthetic_gt(sc)
    with single_thread():
        mog = mog2_ms([f.image for f in frames])
    return Seq(name, frames, gt_at, mog)


@functools.cache
def measure(method: str, name: str) -> dict | None:
    """``method`` over sequence ``name``: CLEAR MOT and the book's §5.3 measures
    (:class:`MOTAccumulator`), the book's CD (mean centre distance of the boxes matched at IoU ≥
    0.5), the mean corner RMSE of those matches (Table 4.2), the share of frames in which every
    ground-truth object is matched and every track matches one (Table 4.3's "correctly
    classified frames"), ms per frame (mean, max, min) and × MOG2, and a rule base's mean
    coverage and updates."""
    seq = sequence(name)
    if seq is None:
        return None
    tr = R.primed(make_tracker(method), seq.frames)  # as granvid track starts on a file
    acc = MOTAccumulator()
    cd: list[float] = []
    rmse: list[float] = []
    correct = scored = 0
    times = []
    cover = []
    got = TrackBoxes(backfills(method))  # the boxes granvid track writes
    with single_thread():
        for f in seq.frames:
            t0 = time.perf_counter()
            ts = tr.update(f)
            times.append(time.perf_counter() - t0)
            got.add(f.index, ts)
    for f in seq.frames:
        g = seq.gt_at(f.index)
        if g is None:
            continue
        ids, boxes = g
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        tid, tb = got.at(f.index)
        acc.update(ids, boxes, tid, tb)
        scored += 1
        if len(boxes):
            cover.append((boxes[0], tid, tb))
        if not len(boxes) or not len(tb):
            correct += not len(boxes) and not len(tb)
            continue
        iou = iou_matrix(boxes, tb)
        hit = iou >= 0.5
        correct += bool(hit.any(axis=1).all() and hit.any(axis=0).all())
        for i, j in enumerate(iou.argmax(axis=1)):
            if hit[i, j]:
                a, b = boxes[i], tb[j]
                cd.append(float(np.hypot(*((a[:2] + a[2:] / 2) - (b[:2] + b[2:] / 2)))))
                rmse.append(float(corner_rmse(a[None], b[None])[0]))
    ms = 1000 * np.array(times)
    steady = ms[10:] if len(ms) > 20 else ms  # past the warm-up (P frames, the first learning)
    out = {**acc.summary(), "CD": float(np.mean(cd)) if cd else np.nan,
           "RMSE": float(np.mean(rmse)) if rmse else np.nan,
           "correct": correct / max(scored, 1), "ms": float(ms.mean()),
           "ms_max": float(steady.max()), "ms_min": float(steady.min()),
           "x_mog2": float(ms.mean() / seq.mog_ms),
           "cover": R.covering(cover) if name == "OTB Crossing" else None}  # fmt: skip
    if hasattr(tr, "updates"):
        cov = [r["coverage"] for r in tr.log if "coverage" in r]
        out["coverage"] = float(np.mean(cov)) if cov else np.nan
        out["updates"] = int(tr.updates)
    return out


def _f(x: float, fmt: str = ".2f") -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return "–"
    return format(x + 0.0, fmt)  # no "-0.00"


def _md(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|---|" + "---:|" * (len(header) - 1)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _seq(name: str) -> str:
    """A sequence's name in prose: synthetic scenes as code."""
    return name if name in REAL else f"`{name}`"


def _split(s: str) -> list[str]:
    """A book table transcribed as ``row|row|…`` (whitespace-separated cells)."""
    return [r.strip() for r in s.replace("\n", "").split("|")]


def _available(names) -> list[str]:
    return [n for n in names if sequence(n) is not None]


def _order(d: dict[str, float], reverse: bool = False) -> list[str]:
    return sorted((k for k in d if not np.isnan(d[k])), key=lambda k: d[k], reverse=reverse)


# -- the tables ---------------------------------------------------------------------------------
@dataclass
class Table:
    id: str
    chapter: int
    title: str
    book: str  # the book's numbers (Markdown), its sequences named
    stand_in: str  # which of our sequences stand in for the book's, and why
    ours: Callable[[], tuple[str, str]]  # → (our table in Markdown, the verdict sentence)


TABLES: list[Table] = []


def table(id: str, chapter: int, title: str, book: str, stand_in: str):
    def deco(fn):
        TABLES.append(Table(id, chapter, title, book.strip(), stand_in.strip(), fn))
        return fn

    return deco


@table(
    "Fig. 1.5-1.6",
    1,
    "Rough entropy over the roughness of object and background (Eq. 1.9)",
    """
The book plots `RE_T` over `(RO_T, RB_T) ∈ [0, 1]²` (Fig. 1.5) and along the diagonal
`RO_T = RB_T` (Fig. 1.6): it is **1 at RO = RB = 1/e** (its maximum) and **0 at (0, 0),
(0, 1), (1, 0) and (1, 1)**.
""",
    "No sequence: the figures plot the function itself (`granvid.rough.rough_entropy`, bases e "
    "and 10).",
)
def fig_1_5():
    from granvid.rough import rough_entropy

    e = np.e
    pts = [(0, 0), (0, 1), (1, 0), (1, 1), (1 / e, 1 / e), (0.1, 0.1), (0.5, 0.5), (1 / e, 0.9)]
    g = np.linspace(0, 1, 1001)
    rows, peak = [], {}
    for a, b in pts:
        rows.append([f"({a:.3f}, {b:.3f})", *(_f(float(rough_entropy(a, b, base=B)), ".4f")
                                             for B in (e, 10.0))])  # fmt: skip
    for B in (e, 10.0):
        grid = rough_entropy(g[:, None], g[None, :], base=B)
        i, j = np.unravel_index(int(np.argmax(grid)), grid.shape)
        peak[B] = (g[i], g[j], float(grid.max()))
    rows.append(
        [
            "maximum over a 1001² grid: (RO, RB), RE",
            *(f"({peak[B][0]:.3f}, {peak[B][1]:.3f}), {peak[B][2]:.4f}" for B in (e, 10.0)),
        ]
    )
    corners = all(float(rough_entropy(a, b, base=B)) == 0 for a, b in pts[:4] for B in (e, 10.0))
    pe = peak[e]
    ok = corners and abs(pe[2] - 1) < 1e-4 and max(abs(pe[0] - 1 / e), abs(pe[1] - 1 / e)) < 1e-3
    verdict = (
        f"with base e, everything: the maximum is {pe[2]:.4f} at RO = RB = 1/e and the four "
        "corners are 0, as the book's figures show. With granvid's default base 10 (SPEC §1.3) "
        f"the corners are 0 too, but RE is 1 at RO = RB = 1/10 and its maximum, "
        f"{peak[10.0][2]:.3f}, lies at 1/e: the book's \"maximum 1 at 1/BASE\" holds for base "
        "e only (the formula is kept as the book writes it)."
        if ok else "not the book's figures: the base-e surface misses its maximum 1 at 1/e or "
        "is not 0 at the corners.")  # fmt: skip
    return _md(["(RO, RB)", "RE, base e (the book's figures)", "RE, base 10 (the default)"],
               rows), verdict  # fmt: skip


@table(
    "2.1",
    2,
    "Reconstruction accuracy of RE-SpTmp (pixel recall, precision, F)",
    """
| sequence (book) | recall | precision | F |
|---|---:|---:|---:|
| Surveillance Scenario (PETS-2000) | 0.85 | 0.86 | 0.85 |
| Walk3 (PETS-2004) | 0.89 | 0.94 | 0.91 |
| 5b (OTCBVS-2007) | 0.86 | 0.95 | 0.90 |
""",
    """
The synthetic `single` scene (one walker on a static camera, its mask exact) stands in for the
book's one-walker sequences, seeds 0-2; CDnet highway dev (the only real sequence with pixel
ground truth) for 5b's multi-object surveillance view, with the ch. 2 segmenters it compares
(TPE as the book defines it, and the granular segmenter).""",
)
def table_2_1():
    from granvid.io import open_source
    from granvid.io.groundtruth import CDnetGroundTruth
    from granvid.metrics.segmentation import CDnetAccumulator, pixel_prf
    from granvid.segment.registry import make_segmenter
    from granvid.track import RESpTmpTracker
    from granvid.types import Box

    rows = []
    for seed in (0, 1, 2):
        s = make_scene("single", frames=150, seed=seed)
        tr, prf = RESpTmpTracker(), []
        for t in range(150):
            rgb, _, inst = s.render(t)
            rec = next((r for r in s.records[t] if r["id"] == 1), None)
            f = Frame(t, t / 15, rgb)
            if t == 0:
                tr.init(f, Box(*rec["visible"]))
                continue
            tk = tr.update(f)
            if rec is not None and rec["visibility"] > 0.99:
                prf.append(pixel_prf(tk.approx.upper, inst == 1))
        p, r, f1 = np.nanmean(np.array(prf), axis=0)
        rows.append([f"synthetic `single`, seed {seed}: RE-SpTmp", _f(r), _f(p), _f(f1)])
    root = R.DATA / "cdnet_highway_dev"
    if (root / "input").is_dir():
        gt = CDnetGroundTruth(root)
        segs = {n: make_segmenter(n) for n in ("tpe", "granular")}
        accs = {n: CDnetAccumulator(gt.roi) for n in segs}
        with open_source(root / "input", stop=900) as src, single_thread():
            for f in src:
                for n, s in segs.items():
                    m = s.apply(f)
                    if 470 <= f.index + 1 <= 900:
                        accs[n].update(m, gt.labels(f.index + 1))
        for n, a in accs.items():
            v = a.summary()
            rows.append([f"CDnet highway 470-900: `segment --method {n}`", _f(v["Re"]),
                         _f(v["Pr"]), _f(v["F"])])  # fmt: skip
    fs = [float(r[3]) for r in rows]
    single = fs[:3]
    verdict = (
        f"RE-SpTmp's reconstruction of one walker reaches F {min(single):.2f}-"
        f"{max(single):.2f} against the book's 0.85-0.91"
    )
    if len(fs) > 3:
        verdict += (
            f"; on the real highway the book's TPE reaches F {fs[3]:.2f} only, and the "
            f"granular segmenter that builds on it {fs[4]:.2f}"
        )
    return _md(["sequence (ours): method", "recall", "precision", "F"], rows), verdict + "."


RB_STAND_IN = """
The book's Kinect hand movements (M2, M4, M7, M9) and IR surveillance (2b, 5b) are not
available. The synthetic scenes (seed 1) stand in for the hand sequences: `single` for M2's
one mover, `appear` for M9 (a second object starts to move after the rule base was learnt),
`stop-go` for M4 (a mover stops, then moves on); CDnet highway dev and TUD-Campus for the
surveillance views."""


def _time_cells(r: dict) -> list[str]:
    return [f"{r['ms']:.1f} ({r['x_mog2']:.2f}×)", f"{r['ms_max']:.1f}", f"{r['ms_min']:.1f}"]


@table(
    "3.3",
    3,
    "Computation time and accuracy of NGrRB and PRB",
    """
| sequence (book) | method | s/frame | max s | min s | CD (px) |
|---|---|---:|---:|---:|---:|
| M2 (hand) | NGrRB | 0.381 | 0.631 | 0.192 | 3.24 |
| M2 | PRB | 0.331 | 0.394 | 0.213 | 6.11 |
| 5b (surveillance, IR) | NGrRB | 0.228 | 0.366 | 0.163 | 3.52 |
| 5b | PRB | 0.186 | 0.267 | 0.155 | 7.16 |
""",
    RB_STAND_IN,
)
def table_3_3():
    rows, better = [], []
    for name in _available(("single", "CDnet highway")):
        res = {m: measure(m, name) for m in ("ngrrb", "prb")}
        for m, r in res.items():
            label = {"ngrrb": "NGrRB", "prb": "PRB"}[m]
            rows.append([name, label, *_time_cells(r), _f(r["CD"], ".1f"),
                         f"{r['MOTA']:.3f} / {r['IDF1']:.3f}"])  # fmt: skip
        n, p = res["ngrrb"], res["prb"]
        better.append((name, n["IDF1"] >= p["IDF1"], n["ms"] / p["ms"], n["CD"], p["CD"]))
    verdict = "; ".join(
        f"on {_seq(nm)} NGrRB is {'more' if b else 'less'} accurate than PRB (IDF1; CD "
        f"{_f(c1, '.1f')} vs {_f(c2, '.1f')} px) at {x:.2f}× its time"
        for nm, b, x, c1, c2 in better
    )
    verdict += (
        " — the book has NGrRB more accurate than PRB at 1.15-1.23× its time. CD here "
        "is over the boxes matched at IoU ≥ 0.5 only, so a method that matches fewer "
        "boxes can have the smaller CD"
    )
    header = ["sequence (ours)", "method", "ms/frame (× MOG2)", "max ms (frame 10 on)",
              "min ms (frame 10 on)", "CD (px)", "MOTA / IDF1"]  # fmt: skip
    return _md(header, rows), verdict + "."


@table(
    "3.4",
    3,
    "Computation time and coverage of NGrRB, RU and NRBFG",
    """
| sequence (book) | method | s/frame | coverage (%) |
|---|---|---:|---:|
| M9 (hand) | NGrRB | 0.222 | 72 |
| M9 | RU | 0.836 | 97 |
| M9 | NRBFG | 0.335 | 95 |
| M4 (hand) | NGrRB | 0.308 | 69 |
| M4 | RU | 0.798 | 96 |
| M4 | NRBFG | 0.369 | 94 |
""",
    RB_STAND_IN,
)
def table_3_4():
    rows, parts = [], []
    for name in _available(("appear", "stop-go", "CDnet highway")):
        res = {m: measure(m, name) for m in ("ngrrb", "ru", "nrbfg")}
        for m, r in res.items():
            rows.append([name, {"ngrrb": "NGrRB", "ru": "RU", "nrbfg": "NRBFG"}[m],
                         f"{r['ms']:.1f} ({r['x_mog2']:.2f}×)", _f(100 * r["coverage"], ".1f"),
                         r["updates"], f"{r['MOTA']:.3f} / {r['IDF1']:.3f}"])  # fmt: skip
        g, u, n = res["ngrrb"], res["ru"], res["nrbfg"]
        parts.append(f"{_seq(name)}: coverage NGrRB {100 * g['coverage']:.1f} / RU "
                     f"{100 * u['coverage']:.1f} / NRBFG {100 * n['coverage']:.1f} %, NRBFG at "
                     f"{n['ms'] / u['ms']:.2f} of RU's time")  # fmt: skip
    verdict = (
        "The book: NRBFG covers nearly what RU covers (94-95 against 96-97 %, NGrRB 69-72 "
        "%) at 0.40-0.46 of RU's time. Ours — " + "; ".join(parts) + ". Our coverages "
        "are all near 100 %: most granules of a frame are background granules of the "
        "commonest class, so few fall in a class the labelled frame never showed"
    )
    header = ["sequence (ours)", "method", "ms/frame (× MOG2)", "coverage (%)", "updates",
              "MOTA / IDF1"]  # fmt: skip
    return _md(header, rows), verdict + "."


@table(
    "3.5",
    3,
    "Computation time and accuracy (CD) of NRBFG against other trackers",
    """
| method (book) | M9 CD | M9 s | M7 CD | M7 s | 5b CD | 5b s | 2b CD | 2b s |
|---|---:|---:|---:|---:|---:|---:|---:|---:|
| NRBFG | 4.78 | 0.325 | 5.54 | 0.258 | 4.23 | 0.308 | 5.52 | 0.386 |
| PLS | 31.42 | 0.275 | 7.21 | 0.323 | 6.32 | 0.341 | 7.02 | 0.441 |
| SPG | 7.06 | 0.390 | 6.86 | 0.356 | 6.22 | 0.395 | 7.42 | 0.495 |
| CEMT | 4.23 | 0.352 | 4.94 | 0.283 | 3.67 | 0.325 | 4.25 | 0.422 |
| LLAS | 4.42 | 0.348 | 4.88 | 0.265 | 3.92 | 0.371 | 4.12 | 0.451 |
| GMOT | 4.75 | 0.365 | 6.21 | 0.289 | 4.11 | 0.398 | 6.22 | 0.462 |
""",
    RB_STAND_IN
    + """ PLS, SPG, CEMT, LLAS and GMOT are not available; the unsupervised trackers
a user of granvid would pick instead stand in for them (NRFT, MOG2 + Norfair, the granular
segmenter + Norfair).""",
)
def table_3_5():
    methods = ("nrbfg", "nrft", "mog2-norfair", "granular-norfair")
    names = _available(("appear", "multi", "CDnet highway", "TUD-Campus"))
    rows, best = [], []
    for m in methods:
        row = [m]
        for nm in names:
            r = measure(m, nm)
            row += [
                f"{_f(r['CD'], '.1f')} / {r['IDF1']:.2f}",
                f"{r['ms']:.1f} ({r['x_mog2']:.1f}×)",
            ]
        rows.append(row)
    for nm in names:
        idf = {m: measure(m, nm)["IDF1"] for m in methods}
        best.append(f"{_seq(nm)}: {max(idf, key=idf.get)}")
    header = ["method (ours)"]
    for nm in names:
        header += [f"{nm} CD px / IDF1", f"{nm} ms (× MOG2)"]
    verdict = (
        "The book has NRBFG the fastest of its six, with a CD behind CEMT and LLAS. "
        "Ours, the best IDF1 per sequence — "
        + "; ".join(best)
        + ". CD alone rewards a tracker that matches few boxes well, so IDF1 stands beside it"
    )
    return _md(header, rows), verdict + "."


@table(
    "4.1",
    4,
    "Effectiveness of the NRS filter's unsupervised labelling (P, RMSE_L, RMSE_P)",
    """
The seed's Table 4.1 is garbled (its 13 columns — 2-b, M10, 14-LD, P-15, NewOcc4, S2-L1 I/N,
P-01 I/N, A-07 I/N, much-132 I/N — lost their alignment). What survives, with the text: P
between 5 and 17 frames per object, **RMSE_L 5.4-14.8 px**, RMSE_P of the same order (4-15 px).
""",
    """
The synthetic `occlusion`, `overlap` and `appear` scenes (seed 1): their objects enter at known
frames and their amodal boxes are exact, which the labelling's RMSE needs.""",
)
def table_4_1():
    from ch4_tracking import table_4_1 as t41

    md = t41(PAGES)
    rows = [[c.strip() for c in line.split("|")[1:-1]] for line in md.splitlines()[2:]]
    vals = np.array([float(r[4]) for r in rows])
    worst = rows[int(vals.argmax())]
    verdict = (
        f"NRFT labels its objects with a corner RMSE of {vals.min():.1f}-{vals.max():.1f} px "
        f"(median {np.median(vals):.1f}) against the book's 5.4-14.8 px, within "
        f"{int(np.max([float(r[2]) for r in rows]))} frames of history (the book's P: "
        f"5-17); the largest is `{worst[0]}` object {worst[1]}"
    )
    return md, verdict + "."


MOT_METHODS = ("nrft", "nrbfg", "mog2-norfair", "granular-norfair")
MOT_NAMES = ("occlusion", "overlap", "appear", "stop-go", "multi", "TUD-Campus", "CDnet highway")
BOOK_TRACKERS = ("MTJSR", "MCIO", "OM", "ALIEN", "JORS", "DeepTrack", "CNT", "NRFT")
BOOK_SEQS = ("2-b", "M10", "14-LD", "P-15", "NewOcc4", "S2-L1", "P-01", "A-07", "much-132")
T42 = """3.2 2.3 0.8 0.56 3.26 1.23 0.97 3.11|2.4 3.7 3.25 3.45 4.15 2.41 2.58 3.35
|11.2 10.7 8.3 5.2 12.3 8.3 8.1 3.98|2.6 2.3 1.8 1.7 4.1 0.8 1.6 0.83
|5.8 8.2 8.9 6.1 9.7 5.1 6.21 2.67
|4.1 3.9 3.65 3.76 3.33 2.88 3.08 3.13|1.8 1.2 2.4 2.2 1.72 1.47 1.13 1.22
|8.2 7.8 7.9 8.1 12.1 3.9 7.8 3.1|2.6 2.4 3.01 3.2 2.22 1.68 1.91 2.13"""
T43 = """98 99 100 100 94 92 93 98|97 96 98 97 95 96 95 97|80 82 83 81 79 88 92 98
|82 85 84 84 83 90 93 96|90 95 93 96 92 96 95 97|93 98 97 98 93 95 91 98|96 99 97 99 97 97 94 98
|86 85 87 90 82 91 96 98|99 97 99 98 98 99 98 97"""


def _book_grid(rows: str) -> str:
    """Tables 4.2-4.3: one row per book sequence, one column per tracker."""
    return _md(["sequence (book)", *BOOK_TRACKERS],
               [[q, *r.split()] for q, r in zip(BOOK_SEQS, _split(rows))])  # fmt: skip


TRACK_STAND_IN = """
The book's nine sequences (2-b, M10, 14-LD, P-15, NewOcc4, S2-L1, P-01, A-07, much-132) are
not available, nor MTJSR, MCIO, OM, ALIEN, JORS, DeepTrack or CNT. The synthetic scenes stand
in for the kinds of sequence the book chose them for (`occlusion` for total occlusion, as 14-LD
and A-07; `overlap` for walkers crossing, as NewOcc4 and much-132; `appear` for new objects, as
S2-L1 and P-01; `stop-go`; `multi`), TUD-Campus and CDnet highway dev for the real views; the
trackers granvid has stand in for the book's."""


@table(
    "4.2",
    4,
    "Average RMSE (px) of the tracked boxes",
    _book_grid(T42),
    TRACK_STAND_IN,
)
def table_4_2():
    return _per_sequence("RMSE", ".2f", "mean corner RMSE (px) of the boxes matched at IoU ≥ 0.5",
                         low=True, book="NRFT has the lowest RMSE on 5 of its 9 sequences, those "
                         "with occlusion (14-LD, NewOcc4, A-07) among them")  # fmt: skip


@table(
    "4.3",
    4,
    "Share of correctly classified frames (%)",
    _book_grid(T43),
    TRACK_STAND_IN
    + """ A frame is correctly classified here when every ground-truth object
has a track at IoU ≥ 0.5 and every track covers one (the book does not define it further).""",
)
def table_4_3():
    return _per_sequence("correct", ".0%", "share of correctly classified frames", low=False,
                         book="NRFT is at 96-98 % on every sequence and the best or tied on 6 of "
                         "its 9")  # fmt: skip


def _per_sequence(key: str, fmt: str, what: str, *, low: bool, book: str) -> tuple[str, str]:
    names = _available(MOT_NAMES)
    rows, wins = [], []
    for nm in names:
        v = {m: measure(m, nm)[key] for m in MOT_METHODS}
        rows.append([nm, *(_f(v[m], fmt) for m in MOT_METHODS)])
        order = _order(v, reverse=not low)
        if len(order) > 1 and v[order[0]] == v[order[1]]:
            wins.append(None)  # a tie for the best (e.g. every tracker at 0 %)
        elif order:
            wins.append(order[0])
    n = sum(w == "nrft" for w in wins)
    verdict = (
        f"The book: {book}. Ours ({what}): NRFT is the best on {n} of our {len(names)} sequences"
    )
    others = {w for w in wins if w not in ("nrft", None)}
    if others:
        verdict += f", {', '.join(sorted(others))} on others"
    if None in wins:
        verdict += f", {wins.count(None)} tied"
    return _md(["sequence (ours)", *MOT_METHODS], rows), verdict + "."


SINGLE_STAND_IN = """
PETS-01 / the Surveillance Scenario, Walk3 and M01 (one object each) are not available. OTB
Crossing (one walker on a static camera, with the published MEEM, MUSTer and STRUCK results
shipped with the data) stands in; RE-SpTmp runs from the first box, OpenCV's CSRT and KCF are the
box trackers a user would pick instead (the book's mean-shift and MoG trackers are not
available). OTE is the mean centre distance (px), MOTP the mean overlap (%) of the frames at IoU
≥ 0.5, and k, f, b the ground-truth-free indices (`granvid trust`: previous box the model)."""


@functools.cache
def crossing_scores() -> dict[str, dict] | None:
    """Per single-target method on OTB Crossing: OTE, MOTP, mean IoU and the mean k, f, b."""
    from ch5_trust import boxes_of_methods
    from granvid.io import open_source
    from granvid.io.groundtruth import read_otb
    from granvid.metrics.tracking import otb_center_error, otb_overlap
    from granvid.metrics.trust import TrustScorer
    from granvid.types import Box

    seq = R.DATA / "otb" / "data" / "Crossing"
    if not (seq / "img").is_dir():
        return None
    gt1 = read_otb(seq / "groundtruth_rect.txt")
    frames = list(open_source(seq))
    out = {}
    for name, b1 in boxes_of_methods(frames, gt1).items():
        sc = TrustScorer()
        ks, fs, bs = [], [], []
        for f, box in zip(frames, b1):
            r = sc.update(f.image, {1: Box(*(box - [1, 1, 0, 0]))})
            if r:
                ks.append(r[0]["k"])
                fs.append(r[0]["f"])
                bs.append(r[0]["b"])
        ov = otb_overlap(b1, gt1)
        ce = otb_center_error(b1, gt1)
        good = ov >= 0.5
        out[name] = {"OTE": float(np.mean(ce)), "MOTP": float(np.mean(ov[good])) if good.any()
                     else np.nan, "IoU": float(np.mean(ov)), "k": float(np.mean(ks)),
                     "f": float(np.mean(fs)), "b": float(np.mean(bs))}  # fmt: skip
    return out


@table(
    "5.1",
    5,
    "Ranking of methods by the k-, f- and b-index",
    """
| sequence (book) | index | rank 1 | rank 2 | rank 3 |
|---|---|---|---|---|
| Surveillance Scenario | k | RE-SpTmp | MoG | MS |
| Surveillance Scenario | f | RE-SpTmp | MS | MoG |
| Surveillance Scenario | b | RE-SpTmp | MoG | MS |
| Walk3 | k | RE-SpTmp | MoG | MS |
| Walk3 | f | RE-SpTmp | MoG | MS |
| Walk3 | b | MoG | RE-SpTmp | MS |
""",
    SINGLE_STAND_IN,
)
def table_5_1():
    s = crossing_scores()
    if s is None:
        return "OTB Crossing is not in `../shared/data`: not measured.", "Not measured."
    by = {
        "k": _order({m: v["k"] for m, v in s.items()}, reverse=True),
        "f": _order({m: v["f"] for m, v in s.items()}),
        "b": _order({m: v["b"] for m, v in s.items()}),
        "ground truth: mean IoU": _order({m: v["IoU"] for m, v in s.items()}, reverse=True),
    }
    rows = [["OTB Crossing", k, *o] for k, o in by.items()]
    truth = by["ground truth: mean IoU"]
    agree = [k for k in ("k", "f", "b") if by[k][0] == truth[0]]
    verdict = (
        f"The book's indices put RE-SpTmp first on 8 of its 9 rankings, as its ground "
        f"truth does. On Crossing the ground truth ranks {truth[0]} first; "
        + (
            f"the {', '.join(agree)} ranking{'s' if len(agree) > 1 else ''} agree"
            if agree
            else "no index agrees"
        )  # fmt: skip
        + f" (k ranks {by['k'][0]} first, f {by['f'][0]}, b {by['b'][0]})"
    )
    header = ["sequence (ours)", "ranked by", *(f"rank {i + 1}" for i in range(len(truth)))]
    return _md(header, rows), verdict + "."


BOOK_14 = tuple("RE-SpTmp MS MoG NRBFG OM PLS CEMT LLAS GMOT MCIO ALIEN NRFT DeepTrack CNT".split())


def _book_rows(cols: list[str], rows: list[str], methods=BOOK_14) -> str:
    return _md(["method (book)", *cols], [[m, *r.split()] for m, r in zip(methods, rows)])


T52 = """23 92% 0.93 0.21 0.18|61 71% 0.7 0.39 0.52|40 82% 0.73 0.32 0.32|22 85% 0.81 0.22 0.24
|23 95% 0.92 0.23 0.16|20 91% 0.91 0.20 0.19|26 93% 0.95 0.26 0.21|18 85% 0.87 0.18 0.15
|26 83% 0.92 0.24 0.21|24 88% 0.86 0.23 0.24|32 91% 0.91 0.26 0.20|29 96% 0.94 0.27 0.15
|19 97% 0.96 0.17 0.13|21 94% 0.92 0.19 0.17"""
T53 = """11 93% 0.94 0.11 0.18|115 28% 0.65 0.49 0.52|20 86% 0.83 0.27 0.32|12 88% 0.91 0.15 0.24
|13 96% 0.93 0.13 0.16|10 93% 0.92 0.10 0.19|16 95% 0.96 0.16 0.21|8 88% 0.88 0.18 0.15
|16 86% 0.94 0.14 0.21|14 91% 0.89 0.13 0.24|22 94% 0.91 0.16 0.20|19 95% 0.95 0.17 0.15
|9 98% 0.97 0.07 0.13|12 94% 0.93 0.09 0.17"""
T54 = """8 94% 0.91 0.14 0.14 0.21 0.28|45 39% 0.71 0.31 0.42 0.66 0.66
|38 55% 0.73 0.29 0.39 0.58 0.54|5 86% 0.89 0.16 0.21 0.11 0.32|7 95% 0.93 0.13 0.14 0.14 0.33
|9 91% 0.94 0.11 0.15 0.32 0.36|6 92% 0.95 0.15 0.19 0.10 0.27|7 90% 0.91 0.19 0.18 0.08 0.29
|8 89% 0.92 0.15 0.21 0.12 0.39|7 92% 0.87 0.12 0.20 0.20 0.28|12 93% 0.90 0.16 0.17 0.17 0.26
|9 94% 0.94 0.18 0.14 0.09 0.29|5 97% 0.96 0.09 0.10 0.06 0.24|6 95% 0.92 0.11 0.15 0.08 0.25"""


def _rho(a, b) -> float:
    from scipy.stats import spearmanr

    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(spearmanr(a, b).statistic) if np.ptp(a) > 0 and np.ptp(b) > 0 else np.nan


def _book_rhos(book_rows: str) -> list[float]:
    """Spearman ρ of OTE with k, f and b across the book's methods of one table."""
    book = np.array([[float(x.rstrip("%")) for x in r.split()[:5]] for r in _split(book_rows)])
    return [_rho(book[:, 0], book[:, c]) for c in (2, 3, 4)]


def _single_target(book_seq: str, book_rows: str, *, ours: bool = True) -> tuple[str, str]:
    """Our Crossing table (``ours``; else a pointer to Table 5.2's) and the verdict: does each
    index follow OTE across the methods, in the book's table and in ours?"""
    s = crossing_scores()
    rb = _book_rhos(book_rows)
    verdict = (f"Across the book's 14 methods on {book_seq}, Spearman ρ of OTE with k, f, b is "
               f"{rb[0]:.2f}, {rb[1]:.2f}, {rb[2]:.2f} (an index that tracks the error has "
               "ρ(OTE, k) < 0 and ρ(OTE, f), ρ(OTE, b) > 0)")  # fmt: skip
    if s is None:
        return "OTB Crossing is not in `../shared/data`: not measured.", verdict + "."
    o = np.array([[v["OTE"], v["k"], v["f"], v["b"]] for v in s.values()])
    ro = [_rho(o[:, 0], o[:, c]) for c in (1, 2, 3)]
    verdict += f"; across our {len(s)} trackers on Crossing {ro[0]:.2f}, {ro[1]:.2f}, {ro[2]:.2f}"
    if "KCF" in s:
        verdict += (f". KCF, stuck on the road after the first frames (mean IoU "
                    f"{s['KCF']['IoU']:.2f}), has the highest k ({s['KCF']['k']:.2f}) and the "
                    f"lowest f ({s['KCF']['f']:.2f})")  # fmt: skip
    if not ours:
        return "Our numbers are those of Table 5.2 (one single-target sequence).", verdict + "."
    rows = [[m, _f(v["OTE"], ".1f"), _f(100 * v["MOTP"], ".0f") + " %", _f(v["IoU"]),
             _f(v["k"]), _f(v["f"]), _f(v["b"])] for m, v in s.items()]  # fmt: skip
    header = ["method (ours)", "OTE (px)", "MOTP", "mean IoU", "k", "f", "b"]
    return _md(header, rows), verdict + "."


@table(
    "5.2",
    5,
    "Single-object tracking: OTE, MOTP and the k-, f-, b-index (PETS-01)",
    _book_rows(["OTE", "MOTP", "k", "f", "b"], _split(T52)),
    SINGLE_STAND_IN,
)
def table_5_2():
    return _single_target("PETS-01", T52)


@table(
    "5.3",
    5,
    "Single-object tracking: OTE, MOTP and the k-, f-, b-index (Walk3)",
    _book_rows(["OTE", "MOTP", "k", "f", "b"], _split(T53)),
    "The same measurement as Table 5.2 (one table of ours for the book's three).",
)
def table_5_3():
    return _single_target("Walk3", T53, ours=False)


@table(
    "5.4",
    5,
    "Single-object tracking with depth: … and the ℵI-, EI-index (M01)",
    _book_rows(["OTE", "MOTP", "k", "f", "b", "ℵI", "EI"], _split(T54)),
    """
M01 is an RGB-D sequence; OTB Crossing has no depth. The depth indices ℵI and E_D are measured
on the synthetic RGB-D scenes in `docs/results/ch5.md` instead.""",
)
def table_5_4():
    md, verdict = _single_target("M01", T54, ours=False)
    return md, verdict + (
        " The depth indices ℵI and EI are not measured here: no real RGB-D sequence is available."
    )


MOT_BOOK_11 = tuple("NRBFG OM PLS CEMT LLAS GMOT MCIO ALIEN NRFT DeepTrack CNT".split())
T55 = """0.79 0.21 0.08 0.25 0.22|0.84 0.16 0.04 0.28 0.19|0.78 0.22 0.1 0.30 0.20
|0.81 0.19 0.08 0.26 0.23|0.75 0.25 0.04 0.19 0.21|0.78 0.22 0.04 0.26 0.20
|0.84 0.16 0.02 0.29 0.19|0.91 0.09 0.00 0.21 0.20|0.88 0.12 0.00 0.22 0.18
|0.85 0.15 0.00 0.23 0.17|0.90 0.10 0.00 0.22 0.19"""
T56 = """0.81 0.19 0.12 0.35 0.32|0.68 0.32 0.30 0.48 0.49|0.48 0.52 0.54 0.61 0.65
|0.79 0.21 0.1 0.36 0.33|0.82 0.18 0.1 0.29 0.31|0.78 0.22 0.08 0.28 0.30
|0.77 0.23 0.1 0.32 0.29
|0.89 0.11 0.12 0.25 0.28|0.88 0.12 0.1 0.33 0.28|0.82 0.18 0.1 0.31 0.26|0.91 0.09 0.1 0.29 0.30"""
MULTI_STAND_IN = """
2b (several walkers) and M4 (one hand stops, a similar one starts) are not available, nor the
book's other trackers. TUD-Campus and CDnet highway dev stand in for 2b, the synthetic `appear`
and `stop-go` scenes for M4; granvid's unsupervised trackers for the book's. TRDR = matched /
ground-truth boxes, FAR = false / (matched + false) boxes, IDC = identity changes per track
(Yin et al.), all at IoU 0.5 (`granvid.metrics.mot`). ℵI and EI need depth (see Table 5.4)."""


def _mot_indices(names: tuple[str, ...], keys: tuple[str, ...], book: str,
                 rank: str | None = None) -> tuple[str, str]:  # fmt: skip
    names = _available(names)
    rows, best = [], []
    for nm in names:
        for m in MOT_METHODS:
            r = measure(m, nm)
            rows.append([nm, m, *(_f(r[k], ".2f") if k != "IDC" else str(int(r[k])) for k in keys),
                         f"{r['MOTA']:.3f} / {r['IDF1']:.3f}"])  # fmt: skip
        ranked = {m: measure(m, nm)["IDF1"] for m in MOT_METHODS}
        key = rank or keys[0]
        by = {m: measure(m, nm)[key] for m in MOT_METHODS}
        low = key in ("OTE", "FAR", "METE")
        first = _order(by, reverse=not low)[0]
        best.append(f"{_seq(nm)}: {first} by {key}, {max(ranked, key=ranked.get)} by IDF1")
    verdict = f"The book: {book}. Ours, the best per sequence — " + "; ".join(best)
    if "OTE" in keys:
        verdict += (
            ". Our OTE is over the boxes matched at IoU ≥ 0.5 only, so a tracker that "
            "matches few boxes can have the smallest"
        )
    return _md(["sequence (ours)", "method", *keys, "MOTA / IDF1"], rows), verdict + "."


@table(
    "5.5",
    5,
    "Multiple objects: TRDR, FAR, IDC (2b)",
    _book_rows(["TRDR", "FAR", "IDC", "ℵI", "EI"], _split(T55), MOT_BOOK_11),
    MULTI_STAND_IN,
)
def table_5_5():
    return _mot_indices(("TUD-Campus", "CDnet highway"), ("TRDR", "FAR", "IDC"),
                        "ALIEN, CNT and NRFT detect the most (TRDR 0.88-0.91) with no identity "
                        "change")  # fmt: skip


@table(
    "5.6",
    5,
    "Objects that appear and stop: TRDR, FAR, IDC (M4)",
    _book_rows(["TRDR", "FAR", "IDC", "ℵI", "EI"], _split(T56), MOT_BOOK_11),
    MULTI_STAND_IN,
)
def table_5_6():
    return _mot_indices(("appear", "stop-go"), ("TRDR", "FAR", "IDC"),
                        "PLS misses the object that starts to move (TRDR 0.48), NRFT, ALIEN and "
                        "CNT find it (0.88-0.91)")  # fmt: skip


OCC_BOOK_9 = ("NRBFG", "OM", "CEMT", "GMOT", "MCIO", "ALIEN", "NRFT", "DeepTrack", "CNT")
T57 = """42.2 56% 0.59|7.9 78% 0.35|31.2 51% 0.57|25.2 60% 0.38|7.8 79% 0.40|8.1 78% 0.42
|3.1 87% 0.34|3.9 85% 0.33|7.8 83% 0.34"""
T58 = """13.4 84% 0.39|3 87% 0.25|9.2 81% 0.37|7.4 90% 0.28|2.4 89% 0.30|3.2 88% 0.22
|2.13 97% 0.24|1.68 95% 0.23|1.91 93% 0.24"""
OCC_STAND_IN = """
A-07 (two walkers entering, then totally occluded by the background) and much-132 (two walkers
overlapping) are not available: the synthetic `occlusion` (a walker passes behind a pillar)
and `overlap` (two walkers cross) scenes stand in, with granvid's trackers for the book's. OTE is
the mean centre distance (px) of matched boxes, MODA = 1 − (misses + false boxes) / ground-truth
boxes, METE the mean per-frame multi-object tracking error of Nawaz et al. (0 is perfect)."""


@table(
    "5.7",
    5,
    "Tracking through total occlusion: OTE, MODA, METE (A-07)",
    _book_rows(["OTE", "MODA", "METE"], _split(T57), OCC_BOOK_9),
    OCC_STAND_IN,
)
def table_5_7():
    return _mot_indices(("occlusion",), ("OTE", "MODA", "METE"),
                        "NRFT has the smallest OTE (3.1 px) and the best MODA (87 %) through total "
                        "occlusion, NRBFG the largest OTE (42.2 px)", rank="MODA")  # fmt: skip


@table(
    "5.8",
    5,
    "Tracking through overlap: OTE, MODA, METE (much-132)",
    _book_rows(["OTE", "MODA", "METE"], _split(T58), OCC_BOOK_9),
    OCC_STAND_IN,
)
def table_5_8():
    return _mot_indices(("overlap",), ("OTE", "MODA", "METE"),
                        "every method but NRBFG and CEMT keeps OTE under 8 px; NRFT has the best "
                        "MODA (97 %)", rank="MODA")  # fmt: skip


CONCEPT_STAND_IN = """
The book's sequences (P-01, 5-b, A-07, Child, M4, cam-132) are not available. The synthetic
`sudden-change`, `stop-go` and `occlusion+sudden-change` scenes (seeds 0-7; their sudden changes
labelled exactly) stand in for the labelled ones; CDnet highway dev (steady traffic, no sudden
change anywhere) for a real surveillance view."""


@functools.cache
def concept_runs() -> dict:
    from ch7_concept import highway, patterns, sudden

    out = {"sudden": sudden({}), "patterns": patterns()}
    out["highway"] = highway() if (R.DATA / "cdnet_highway_dev").is_dir() else None
    return out


@table(
    "7.2",
    7,
    "Motion entropy of the objects by their movement",
    """
The seed's Table 7.2 lists ME per region of the frames of Fig. 7.7; its layout is garbled. Its
text: **continuous movers ME < 0.1** (almost always), **random movers / new objects 0.6-0.85**,
**sudden changes > 0.9**.""",
    """
The synthetic `random-motion` scene (seeds 0-3): a walker moving steadily and jittering
distractors (random movers) with exact identities.""",
)
def table_7_2():
    pat, med = concept_runs()["patterns"]
    rows = []
    for k, c in pat.items():
        tot = sum(c.values()) or 1
        rows.append(
            [
                k,
                sum(c.values()),
                _f(med[k]),
                ", ".join(f"{cls} {100 * c[cls] / tot:.0f} %" for cls in sorted(c)),
            ]
        )
    verdict = (
        f"The walker's median ME is {med['walker']:.2f} (book: < 0.1 for continuous "
        f"movers) and the distractors' {med['distractor']:.2f} (book: 0.6-0.85 for random "
        "movers)"
    )
    return _md(["object (ours)", "observations", "median ME", "classes"], rows), verdict + "."


@table(
    "7.3",
    7,
    "Accuracy of Algorithm 6 in identifying frames with sudden changes (FSD)",
    """
| sequence (book) | P-01 | 5-b | A-07 | Child | M4 | cam-132 |
|---|---:|---:|---:|---:|---:|---:|
| TP frames | 65 | 22 | 56 | 11 | 65 | 78 |
| FP frames | 6 | 4 | 5 | 2 | 12 | 8 |
| accuracy TP / (TP + FP) (%) | 91 | 84 | 92 | 85 | 84 | 90 |
""",
    CONCEPT_STAND_IN,
)
def table_7_3():
    r = concept_runs()
    rows = []
    for sc, (tp, n, good, m) in r["sudden"].items():
        rows.append([f"{sc} (seeds 0-7)", f"{tp} of {n}", m - good, _f(100 * good / m, ".0f")
                     if m else "–"])  # fmt: skip
    h = r["highway"]
    if h is not None:
        rows.append([f"CDnet highway ({h['frames']} frames, no sudden change)", "0 of 0",
                     h["events"], "–"])  # fmt: skip
    precs = [100 * g / m for _, (_, _, g, m) in r["sudden"].items() if m]
    verdict = (
        f"The book's accuracy is 84-92 %; ours on the synthetic scenes "
        f"{min(precs):.0f}-{max(precs):.0f} %"
    )
    if h is not None:
        verdict += (
            f", and {h['events']} false event(s) on the highway, where nothing sudden "
            f"happens ({1000 * h['events'] / h['frames']:.1f} per 1000 frames)"
        )
    header = ["sequence (ours)", "labelled changes found (±2 frames)", "false events",
              "TP / (TP + FP) (%)"]  # fmt: skip
    return _md(header, rows), verdict + "."


@table(
    "7.4",
    7,
    "Frames reduced from further processing",
    """
| sequence (book) | P-01 | 5-b | A-07 | Child | M4 | cam-132 |
|---|---:|---:|---:|---:|---:|---:|
| frames | 350 | 130 | 250 | 85 | 65 | 460 |
| frames with ME > 0.9 | 65 | 22 | 56 | 11 | 12 | 78 |
| gain (%) | 81.15 | 85.33 | 77.6 | 87.65 | 81.5 | 83 |
""",
    CONCEPT_STAND_IN,
)
def table_7_4():
    from granvid.concept import Conceptualizer
    from granvid.outputs import ConceptFiles

    rows = []
    import tempfile

    for sc in ("sudden-change", "stop-go", "occlusion+sudden-change"):
        s = make_scene(sc, frames=150, seed=1)
        with tempfile.TemporaryDirectory() as tmp:
            rec = ConceptFiles(tmp, highlight_jpegs=False)
            cz = Conceptualizer()
            for t in range(150):
                f = Frame(t, t / 15, s.render(t)[0])
                rec.add(f, cz.update(f))
            rec.close()
            v = rec.summary()
        rows.append([f"{sc} (seed 1)", rec.n, v["highlights"], _f(100 * v["reduction"], ".1f")])
    h = concept_runs()["highway"]
    if h is not None:
        rows.append(
            ["CDnet highway", h["frames"], h["highlights"], _f(100 * h["reduction"], ".1f")]
        )
    gains = [float(r[3]) for r in rows]
    verdict = (
        f"The book's gain is 77.6-87.7 %; ours {min(gains):.1f}-{max(gains):.1f} % of the "
        "frames need no further processing"
    )
    return _md(["sequence (ours)", "frames", "highlight frames", "gain (%)"], rows), verdict + "."


@table(
    "7.6",
    7,
    "Live (IoT) against offline: frames where the LED glowed",
    """
| sequence (book) | P-01 | 5-b | A-07 | Child | M4 | cam-132 | real-time 1 | real-time 2 |
|---|---:|---:|---:|---:|---:|---:|---:|---:|
| frames | 350 | 130 | 250 | 85 | 65 | 460 | 90 | 110 |
| LED glowed (Raspberry Pi) | 62 | 20 | 55 | 10 | 12 | 76 | 46 | 32 |
| ME > 0.9 (PC) | 65 | 22 | 56 | 11 | 12 | 78 | 48 | 33 |
""",
    """
No Raspberry Pi here: the synthetic `sudden-change` scene (seed 0) as an H.264 file replayed by
`granvid watch`'s live runner at 30 frames/s (15 fps at 2×) on this machine, against the same
file processed offline.""",
)
def table_7_6():
    from ch7_concept import live

    r = live()
    off, on = sorted(r["offline"]), sorted(r["event_frames"])
    same = sum(any(abs(a - b) <= 2 for b in on) for a in off)
    rows = [["sudden-change (seed 0), 150 frames", f"{len(off)} at {off}", f"{len(on)} at {on}",
             f"{same} of {len(off)}", r["dropped"]]]  # fmt: skip
    verdict = (
        f"The book's Raspberry Pi lost 0-3 of the PC's frames per sequence; live, ours "
        f"raised {len(on)} event(s) against {len(off)} offline, {same} at the same frame "
        f"(±2), with {r['dropped']} frame(s) dropped"
    )
    header = ["sequence (ours)", "events offline", "events live", "the same (±2 frames)",
              "frames dropped live"]  # fmt: skip
    return _md(header, rows), verdict + "."


@table(
    "7.5",
    7,
    "Time and accuracy (CD) of the conceptualization's tracking against trackers",
    "The seed keeps Table 7.5's caption and text only (its numbers are lost): the "
    "conceptualization's tracking needs less time than the compared trackers, and is not "
    "always the most accurate.",
    "Nothing to put beside lost numbers.",
)
def table_7_5():
    return (
        "Not reproduced: the book's numbers are lost. Our conceptualization's cost per "
        "frame is in `benchmarks/README.md` (`granvid bench concept`)."
    ), ("Nothing to compare.")


@table(
    "6.x",
    6,
    "The chapter's experiments (GrDLODT, Z-number descriptions)",
    "The seed keeps no numbers of chapter 6's tables: SPEC §6 marks what it reconstructs "
    "**[reconstruction]**.",
    "Nothing to put beside lost numbers.",
)
def table_6():
    return (
        "Not reproduced: the book's numbers are lost. Ours are the tables above on this "
        "page (`benchmarks/ch6_grdl.py`)."
    ), "Nothing to compare."


# -- the pages ----------------------------------------------------------------------------------
def render(t: Table) -> str:
    t0 = time.perf_counter()
    ours, verdict = t.ours()
    print(f"table {t.id}: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    name = t.id if t.id.startswith("Fig") else f"Table {t.id}"
    return "\n".join([
        f"<!-- book-table {t.id} -->", f"### Book {name}: {t.title}", "",
        "**The book:**", "", t.book, "", f"**Ours.** {t.stand_in}", "", ours, "",
        f"Reproduce: `{COMMAND.format(id=t.id.replace(' ', ''))}`.", "",
        f"**What agrees:** {verdict}",
        f"<!-- /book-table {t.id} -->"])  # fmt: skip


HEADER = """## The book's tables beside ours

Generated by `make tables` (`benchmarks/book_tables.py`; do not edit between the markers): for
each of the chapter's tables whose numbers survive in the book's text, the book's numbers, ours
on the data we have, the command for ours, and what agrees. Measured on this repository's 2-core
machine, one thread; times also as a multiple of OpenCV MOG2 on the same frames."""


def write_page(chapter: int, blocks: dict[str, str], tables: list[Table]) -> Path:
    """Put the chapter's table blocks into its page: a whole new section when the page has no
    markers, else each block replaced in place (a block not there yet goes before the end
    marker)."""
    page = PAGES / f"ch{chapter}.md"
    text = page.read_text() if page.exists() else f"# Chapter {chapter}\n"
    if BEGIN not in text:
        text = text.rstrip("\n") + f"\n\n{BEGIN}\n{END}\n"
    # the section's heading and introduction, as this script writes them now
    head = re.compile(rf"{re.escape(BEGIN)}\n(## The book's tables beside ours\n.*?)?(?=<!-- "
                      rf"book-table |{re.escape(END)})", re.S)  # fmt: skip
    text = head.sub(lambda _m: f"{BEGIN}\n{HEADER}\n\n", text, count=1)
    for t in tables:
        if t.id not in blocks:
            continue
        pat = re.compile(rf"<!-- book-table {re.escape(t.id)} -->.*?<!-- /book-table "
                         rf"{re.escape(t.id)} -->", re.S)  # fmt: skip
        if pat.search(text):
            text = pat.sub(lambda _m, b=blocks[t.id]: b, text)
        else:
            text = text.replace(END, f"\n{blocks[t.id]}\n\n{END}")
    text = re.sub(r"\n{3,}", "\n\n", text)
    page.write_text(text)
    return page


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="table ids, comma separated (e.g. 3.4,5.1,Fig.1.5-1.6)")
    ap.add_argument("--list", action="store_true", help="list the tables and exit")
    args = ap.parse_args(argv)
    if args.list:
        for t in TABLES:
            print(f"ch{t.chapter}  {t.id:14s} {t.title}")
        return 0
    want = None if not args.only else {s.strip().replace(" ", "") for s in args.only.split(",")}
    chosen = [t for t in TABLES if want is None or t.id.replace(" ", "") in want]
    if want and len(chosen) != len(want):
        known = ", ".join(t.id.replace(" ", "") for t in TABLES)
        print(f"book_tables: unknown table id in {args.only!r} (known: {known})", file=sys.stderr)
        return 2
    if not R.DATA.is_dir():
        print(f"book_tables: note: {R.DATA} is absent; the real-sequence rows are left out",
              file=sys.stderr)  # fmt: skip
    for ch in sorted({t.chapter for t in chosen}):
        mine = [t for t in chosen if t.chapter == ch]
        page = write_page(ch, {t.id: render(t) for t in mine}, mine)
        print(f"{page.relative_to(ROOT)}: {', '.join(t.id for t in mine)}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
