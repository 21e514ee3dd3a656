"""NRFT's per-frame cost on real frames as *paired* ratios to MOG2.

    .venv/bin/python benchmarks/paired_cost.py [--reps 7]

On a shared host the speed drifts within seconds (MOG2 ran at 1.2 and 2.2 ms a frame in two
rows of one ``granvid bench`` run), so a best-of-N of the method and a best-of-N of MOG2 taken
a minute apart can differ by a third. Here each method is paired with MOG2 as ``granvid bench``
pairs its rows (:func:`granvid.bench.paired_ms`): every round runs MOG2 (OpenCV's defaults,
shadows off, a fresh model) and then the method on the same frames, and the round with the
median ratio is reported. Frames:
CDnet highway 470-589 and TUD-Campus, at 240 px, one thread (``granvid.bench.single_thread``).
Methods: NRFT with its default preset (``granular``), ``--preset book``, and the main job's
tracking and conceptualization (``ConceptConfig.tracks()``, what ``granvid analyze`` runs
besides the trust indices), and chapter 7 on its own with the book's motion granules
(``granvid conceptualize``'s default).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import realdata as R  # noqa: E402
from granvid.bench import paired_ms, single_thread  # noqa: E402
from granvid.concept import ConceptConfig, Conceptualizer  # noqa: E402
from granvid.track.registry import make_tracker  # noqa: E402

METHODS = {
    "nrft (default, granular)": lambda: make_tracker("nrft"),
    "nrft --preset book": lambda: make_tracker("nrft", "book"),
    "tracks + concept (analyze without trust)": lambda: Conceptualizer(ConceptConfig.tracks()),
    "concept, motion granules (granvid conceptualize)": lambda: Conceptualizer(ConceptConfig()),
}


def paired(frames: list, reps: int) -> dict[str, float]:
    """Per method, its ratio to MOG2 (:func:`granvid.bench.paired_ms`: the median of ``reps``
    rounds of MOG2 and the method on the same frames)."""
    images = [f.image for f in frames]
    out: dict[str, float] = {}
    with single_thread():
        for name, make in METHODS.items():

            def go(make=make) -> None:
                stage = make()
                for f in frames:
                    stage.update(f)

            go()  # one untimed pass: numba's cache loads are not counted
            ms, mog = paired_ms(go, images, repeat=reps)
            out[name] = ms / mog
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=7)
    args = ap.parse_args()
    seqs = {"CDnet highway 470-589": (R.cdnet, slice(469, 589)), "TUD-Campus": (R.tud, slice(None))}
    print("| method | " + " | ".join(f"{s} × MOG2" for s in seqs) + " |")
    print("|---|" + "---:|" * len(seqs))
    res = {}
    for name, (load, sel) in seqs.items():
        seq = load(240)
        if seq is None:
            print(f"{name}: not in ../shared/data, skipped", file=sys.stderr)
            continue
        res[name] = paired(seq.frames[sel], args.reps)
    for m in METHODS:
        cells = [f"{r[m]:.2f}" for r in res.values()]
        print(f"| {m} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
