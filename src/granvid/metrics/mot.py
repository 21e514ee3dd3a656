"""Multi-object tracking measures: CLEAR MOT (Bernardin & Stiefelhagen 2008) and the identity
measures (Ristani et al. 2016), with py-motmetrics' matching rules so numbers agree with it.

Per frame (:meth:`MOTAccumulator.update`), with distance ``1 − IoU`` and pairs farther than
``1 − iou_threshold`` not allowed:

1. pairs matched in the previous frame stay matched while still allowed;
2. the remaining objects and hypotheses are matched by minimum total distance (Hungarian);
   a match whose object was last matched to another hypothesis is an identity switch;
3. unmatched objects are misses (FN), unmatched hypotheses false positives (FP).

Summary: ``MOTA = 1 − (FN + FP + IDSW) / GT``; ``MOTP`` = mean distance of matches (py-motmetrics'
convention, ``1 − IoU``); FRAG = interruptions of an object's tracked span; MT / PT / ML = objects
tracked in ≥ 80 %, 20–80 %, < 20 % of their frames. Identity: the one-to-one assignment of object
ids to hypothesis ids maximising frames matched within the threshold gives IDTP; ``IDF1 =
2 IDTP / (2 IDTP + IDFP + IDFN)``.

On the same matches, the book's §5.3 measures: OTE (Black et al. 2003) = mean distance of the
matched box centres; TRDR = matched / ground-truth detections; FAR = FP / (matched + FP); TDR =
mean over ground-truth objects of the share of their frames that are matched; MODA (Kasturi et
al. 2009) = ``1 − (FN + FP) / GT``; MODP = mean over frames with matches of the mean IoU of the
matches. **[decision]** "matched" is py-motmetrics' IoU ≥ 0.5 assignment for all of them.

Also from §5.2 (**[decision]**s, the papers' prose read on these matches):

- IDC (Yin et al. 2007): identity changes counted per *system* track — each time a hypothesis is
  matched to a different ground-truth object than at its previous match (IDSW counts the same
  from the objects' side);
- METE (Nawaz et al. 2014), per frame ``(Σ_matches (1 − IoU) + |n_gt − n_hyp|) / max(n_gt,
  n_hyp)`` (accuracy plus cardinality error, normalised; 0 for a frame with neither), averaged
  over frames; lower is better;
- MELT (Nawaz et al. 2014): ground-truth objects are assigned one-to-one to hypothesis tracks by
  maximal total IoU over the sequence; object i's lost-track ratio at threshold τ is the share
  of its frames where its IoU with its own hypothesis is below τ (absent = 0); MELT is the mean
  over objects and over τ = 0.01, 0.02, …, 1 (parameter-free); lower is better. An identity
  change makes the frames after it "lost", which is how MELT sees them.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from granvid.errors import ParameterError
from granvid.types import iou_matrix

__all__ = ["MOTAccumulator", "mot_metrics", "combine", "MOT_METRIC_NAMES"]

MOT_METRIC_NAMES = (
    "IDF1",
    "IDP",
    "IDR",
    "Rcll",
    "Prcn",
    "GT_IDs",
    "MT",
    "PT",
    "ML",
    "FP",
    "FN",
    "IDSW",
    "FRAG",
    "MOTA",
    "MOTP",
)


@dataclass
class _Frame:
    oids: np.ndarray
    hids: np.ndarray
    ok: np.ndarray  # allowed pairs (IoU ≥ threshold), |oids| × |hids|
    iou: np.ndarray  # |oids| × |hids|
    matched: dict[int, int] = field(default_factory=dict)


class MOTAccumulator:
    """Feed frames, then :meth:`summary` (py-motmetrics' accumulator habit).

    >>> acc = MOTAccumulator()
    >>> acc.update([1], [[0, 0, 10, 10]], [7], [[1, 0, 10, 10]])  # the frame's matches
    {1: 7}
    >>> round(acc.summary()["MOTA"], 3)
    1.0
    """

    def __init__(self, *, iou_threshold: float = 0.5) -> None:
        if not 0 < iou_threshold <= 1:
            raise ParameterError(f"iou_threshold must be in (0, 1], got {iou_threshold}")
        self.iou_threshold = iou_threshold
        self._last: dict[int, int] = {}  # object -> last matched hypothesis
        self._frames: list[_Frame] = []
        self.fp = self.fn = self.idsw = self.matches = 0
        self.dist_sum = 0.0
        self.centre_err = 0.0
        self.modp_sum = 0.0
        self.modp_frames = 0
        self._obj_frames: dict[int, list[bool]] = defaultdict(list)  # per object: matched?

    def update(self, oids, oboxes, hids, hboxes) -> dict[int, int]:
        """Add one frame: ground-truth ids and ``x, y, w, h`` boxes, hypothesis ids and boxes.
        Returns the matches ``{object id: hypothesis id}``."""
        oids = np.asarray(oids, np.int64).reshape(-1)
        hids = np.asarray(hids, np.int64).reshape(-1)
        ob = np.asarray(oboxes, np.float64).reshape(-1, 4)
        hb = np.asarray(hboxes, np.float64).reshape(-1, 4)
        if ob.shape[0] != oids.size or hb.shape[0] != hids.size:
            raise ParameterError("one box per id is needed")
        if len(set(oids.tolist())) != oids.size or len(set(hids.tolist())) != hids.size:
            raise ParameterError("an id appears twice in one frame")
        if np.any(ob[:, 2:] < 0) or np.any(hb[:, 2:] < 0):
            raise ParameterError("boxes must have non-negative width and height")
        iou = iou_matrix(ob, hb) if oids.size and hids.size else np.zeros((oids.size, hids.size))
        dist = 1.0 - iou
        ok = iou >= self.iou_threshold - 1e-12
        matches: dict[int, int] = {}
        orow = {int(o): i for i, o in enumerate(oids)}
        hcol = {int(h): j for j, h in enumerate(hids)}
        used_o, used_h = set(), set()
        for o, h in self._last.items():  # 1. keep last frame's pairs that are still allowed
            if o in orow and h in hcol and ok[orow[o], hcol[h]] and h not in used_h:
                matches[o] = h
                used_o.add(o)
                used_h.add(h)
        ro = [i for i, o in enumerate(oids) if int(o) not in used_o]
        rh = [j for j, h in enumerate(hids) if int(h) not in used_h]
        if ro and rh:  # 2. Hungarian on the rest
            sub = dist[np.ix_(ro, rh)]
            allowed = ok[np.ix_(ro, rh)]
            cost = np.where(allowed, sub, 1e6)
            r, c = linear_sum_assignment(cost)
            for i, j in zip(r, c):
                if allowed[i, j]:
                    o, h = int(oids[ro[i]]), int(hids[rh[j]])
                    if o in self._last and self._last[o] != h:
                        self.idsw += 1
                    matches[o] = h
        for o, h in matches.items():
            self.dist_sum += float(dist[orow[o], hcol[h]])
            a, b = ob[orow[o]], hb[hcol[h]]
            self.centre_err += float(
                np.hypot(a[0] + a[2] / 2 - b[0] - b[2] / 2, a[1] + a[3] / 2 - b[1] - b[3] / 2)
            )
        if matches:
            self.modp_sum += 1.0 - float(
                np.mean([dist[orow[o], hcol[h]] for o, h in matches.items()])
            )
            self.modp_frames += 1
        self.matches += len(matches)
        self.fn += oids.size - len(matches)
        self.fp += hids.size - len(matches)
        for o in oids:
            self._obj_frames[int(o)].append(int(o) in matches)
        self._last.update(matches)
        self._frames.append(_Frame(oids, hids, ok, iou, matches))
        return matches

    # -- summary ---------------------------------------------------------------------------------
    def _identity(self) -> tuple[int, int, int]:
        oset = sorted({int(o) for f in self._frames for o in f.oids})
        hset = sorted({int(h) for f in self._frames for h in f.hids})
        oi = {o: i for i, o in enumerate(oset)}
        hi = {h: j for j, h in enumerate(hset)}
        overlap = np.zeros((len(oset), len(hset)))
        for f in self._frames:
            if f.ok.size:
                r, c = np.nonzero(f.ok)
                for a, b in zip(r, c):
                    overlap[oi[int(f.oids[a])], hi[int(f.hids[b])]] += 1
        n_gt = sum(f.oids.size for f in self._frames)
        n_hyp = sum(f.hids.size for f in self._frames)
        idtp = 0
        if overlap.size:
            r, c = linear_sum_assignment(-overlap)
            idtp = int(overlap[r, c].sum())
        return idtp, n_hyp - idtp, n_gt - idtp

    def _book_measures(self) -> dict[str, float]:
        """IDC, METE and MELT (see the module docstring)."""
        idc, hyp_last = 0, {}
        mete = []
        for f in self._frames:
            for o, h in f.matched.items():
                if h in hyp_last and hyp_last[h] != o:
                    idc += 1
                hyp_last[h] = o
            n = max(f.oids.size, f.hids.size)
            if n:
                acc = sum(
                    1.0
                    - float(f.iou[np.flatnonzero(f.oids == o)[0], np.flatnonzero(f.hids == h)[0]])
                    for o, h in f.matched.items()
                )
                mete.append((acc + abs(f.oids.size - f.hids.size)) / n)
        oset = sorted({int(o) for f in self._frames for o in f.oids})
        hset = sorted({int(h) for f in self._frames for h in f.hids})
        melt = float("nan")
        if oset:
            oi = {o: i for i, o in enumerate(oset)}
            hi = {h: j for j, h in enumerate(hset)}
            total = np.zeros((len(oset), len(hset)))
            per_obj: list[list[tuple[int, np.ndarray]]] = [[] for _ in oset]
            for f in self._frames:
                ri = [oi[int(o)] for o in f.oids]
                ci = [hi[int(h)] for h in f.hids]
                if ri and ci:
                    total[np.ix_(ri, ci)] += f.iou
                for a, r in enumerate(ri):
                    row = np.zeros(len(hset))
                    if ci:
                        row[ci] = f.iou[a]
                    per_obj[r].append(row)
            own = np.full(len(oset), -1)
            if total.size:
                r, c = linear_sum_assignment(-total)
                own[r] = c
            taus = np.arange(1, 101) / 100.0
            lost = []
            for i, rows in enumerate(per_obj):
                v = np.array([row[own[i]] if own[i] >= 0 else 0.0 for row in rows])
                lost.append(np.mean(v[:, None] < taus[None, :]))
            melt = float(np.mean(lost))
        return {
            "IDC": idc,
            "METE": float(np.mean(mete)) if mete else float("nan"),
            "MELT": melt,
        }

    def summary(self) -> dict[str, float]:
        """The measures of :data:`MOT_METRIC_NAMES` (plus ``GT``, ``matches``, ``IDTP``…)."""
        n_gt = self.matches + self.fn
        idtp, idfp, idfn = self._identity()
        mt = pt = ml = frag = 0
        for seq in self._obj_frames.values():
            s = np.asarray(seq, bool)
            ratio = s.mean() if s.size else 0.0
            if ratio >= 0.8:
                mt += 1
            elif ratio < 0.2:
                ml += 1
            else:
                pt += 1
            hit = np.flatnonzero(s)
            if hit.size:
                span = s[hit[0] : hit[-1] + 1]
                frag += int(np.count_nonzero(span[1:] & ~span[:-1]))

        def ratio(a: float, b: float) -> float:
            return a / b if b else float("nan")

        return {
            "IDF1": ratio(2 * idtp, 2 * idtp + idfp + idfn),
            "IDP": ratio(idtp, idtp + idfp),
            "IDR": ratio(idtp, idtp + idfn),
            "Rcll": ratio(self.matches, n_gt),
            "Prcn": ratio(self.matches, self.matches + self.fp),
            "GT_IDs": len(self._obj_frames),
            "MT": mt,
            "PT": pt,
            "ML": ml,
            "FP": self.fp,
            "FN": self.fn,
            "IDSW": self.idsw,
            "FRAG": frag,
            "MOTA": 1.0 - ratio(self.fn + self.fp + self.idsw, n_gt),
            "MOTP": ratio(self.dist_sum, self.matches),
            "GT": n_gt,
            "matches": self.matches,
            "IDTP": idtp,
            "IDFP": idfp,
            "IDFN": idfn,
            "dist_sum": self.dist_sum,
            # book §5.3 measures on the same matches (Black et al. 2003; Kasturi et al. 2009)
            "OTE": ratio(self.centre_err, self.matches),
            "TRDR": ratio(self.matches, n_gt),
            "FAR": ratio(self.fp, self.matches + self.fp),
            "TDR": float(np.mean([np.mean(v) for v in self._obj_frames.values()]))
            if self._obj_frames
            else float("nan"),
            "MODA": 1.0 - ratio(self.fn + self.fp, n_gt),
            "MODP": ratio(self.modp_sum, self.modp_frames),
            **self._book_measures(),
        }


def combine(summaries: list[dict[str, float]]) -> dict[str, float]:
    """Measures over several sequences at once (py-motmetrics' OVERALL row): counts are summed,
    ratios recomputed from the sums."""
    if not summaries:
        raise ParameterError("no sequences to combine")
    tot = {
        k: sum(s[k] for s in summaries)
        for k in (
            "GT_IDs",
            "MT",
            "PT",
            "ML",
            "FP",
            "FN",
            "IDSW",
            "FRAG",
            "GT",
            "matches",
            "IDTP",
            "IDFP",
            "IDFN",
            "dist_sum",
        )
    }

    def ratio(a: float, b: float) -> float:
        return a / b if b else float("nan")

    i, fp, fn = tot["IDTP"], tot["IDFP"], tot["IDFN"]
    return {
        **tot,
        "IDF1": ratio(2 * i, 2 * i + fp + fn),
        "IDP": ratio(i, i + fp),
        "IDR": ratio(i, i + fn),
        "Rcll": ratio(tot["matches"], tot["GT"]),
        "Prcn": ratio(tot["matches"], tot["matches"] + tot["FP"]),
        "MOTA": 1.0 - ratio(tot["FN"] + tot["FP"] + tot["IDSW"], tot["GT"]),
        "MOTP": ratio(tot["dist_sum"], tot["matches"]),
    }


def mot_metrics(gt, pred, *, iou_threshold: float = 0.5) -> dict[str, float]:
    """Evaluate two :class:`~granvid.io.groundtruth.MOTTable` s frame by frame."""
    acc = MOTAccumulator(iou_threshold=iou_threshold)
    frames = np.union1d(gt.frames, pred.frames)
    for f in frames:
        oi, ob = gt.at(int(f))
        hi, hb = pred.at(int(f))
        acc.update(oi, ob, hi, hb)
    return acc.summary()
