"""Rough rule bases over coded attributes (book §3.3-3.4, SPEC §3.2-3.3): learnt from labelled
objects (pixels or granules) with their counts, applied through a lookup table, measured with
:mod:`granvid.rough` (dependency, reducts, core, rules)."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
from numba import njit

from granvid.errors import ParameterError
from granvid.rough import DecisionRule, InformationTable

__all__ = [
    "RuleBase",
    "PIXEL_VALUES",
    "GRANULE_VALUES",
    "granule_relations",
    "reduced_prb",
]

#: the values of PRB's attributes: changes (T_*) 0 / 1, models (RGB_V, D_V, Sp_L) Ou / W
PIXEL_VALUES = {"T": (0, 1), "V": ("Ou", "W")}
#: the values of NGrRB's attributes, in code order (SPEC §3.3)
GRANULE_VALUES = ("NB", "PB", "Be", "CC")


class RuleBase:
    """A decision table over ``m`` coded condition attributes (``values[k]`` names attribute
    ``k``'s codes ``0..len-1``), decision object (``O``) or background (``B``).

    :meth:`learn` counts, per condition class (one combination of codes), the labelled objects
    of each decision; a class decides by its majority (ties: background), its certainty is the
    majority's share, and a class no labelled object fell in is *uncovered*. :meth:`apply`
    decides coded objects through lookup tables (no Python loop over pixels or granules)."""

    def __init__(
        self,
        attributes: Sequence[str],
        values: Sequence[Sequence[object]],
        counts: np.ndarray,
    ) -> None:
        if len(attributes) != len(values) or not attributes:
            raise ParameterError("one value list per attribute, and at least one attribute")
        self.attributes = tuple(attributes)
        self.values = tuple(tuple(v) for v in values)
        self.shape = tuple(len(v) for v in self.values)
        n = int(np.prod(self.shape))
        counts = np.asarray(counts, np.int64)
        if counts.shape != (n, 2):
            raise ParameterError(f"counts must be {n} × 2 (background, object), got {counts.shape}")
        self.counts = counts
        tot = counts.sum(axis=1)
        self.covered = tot > 0
        self.decision = counts[:, 1] > counts[:, 0]
        with np.errstate(invalid="ignore", divide="ignore"):
            self.certainty = np.where(self.covered, counts.max(axis=1) / tot, 0.0)

    # -- construction ------------------------------------------------------------------------------
    def encode(self, codes: np.ndarray) -> np.ndarray:
        """The condition class of each coded object (``... × m`` → ``...``). Codes are not
        range-checked here (:meth:`learn` checks them); a table of at most 256 classes gives
        ``uint8`` classes, computed in place, column by column."""
        c = np.asarray(codes)
        if c.shape[-1] != len(self.shape):
            raise ParameterError(f"need {len(self.shape)} attribute codes, got {c.shape[-1]}")
        if self.counts.shape[0] <= 256:
            k = np.zeros(c.shape[:-1], np.uint8)
            for a, s in enumerate(self.shape):
                if a:
                    k *= np.uint8(s)
                np.add(k, c[..., a], out=k, casting="unsafe")
            return k
        flat = c.reshape(-1, len(self.shape)).T
        return np.ravel_multi_index(tuple(flat), self.shape).reshape(c.shape[:-1])

    @classmethod
    def learn(
        cls,
        attributes: Sequence[str],
        values: Sequence[Sequence[object]],
        codes: np.ndarray,
        decision: np.ndarray,
        weights: np.ndarray | None = None,
    ) -> RuleBase:
        """Learn from ``codes`` (``N × m``) labelled ``decision`` (``N`` bool, True = object),
        each object counted ``weights`` times (default once)."""
        rb = cls(attributes, values, np.zeros((int(np.prod([len(v) for v in values])), 2)))
        codes = np.asarray(codes)
        cls_ = rb.encode(codes).ravel()  # checks the number of attributes
        flat = codes.reshape(-1, codes.shape[-1])
        if codes.size and (flat.min() < 0 or (flat >= rb.shape).any()):
            raise ParameterError(f"attribute codes must lie in 0..{np.subtract(rb.shape, 1)}")
        d = np.asarray(decision, bool).ravel()
        if d.size != cls_.size:
            raise ParameterError(f"{cls_.size} coded objects but {d.size} decisions")
        w = None if weights is None else np.asarray(weights, np.float64).ravel()
        n = rb.counts.shape[0]
        counts = np.stack(
            [
                np.bincount(cls_[~d], None if w is None else w[~d], minlength=n),
                np.bincount(cls_[d], None if w is None else w[d], minlength=n),
            ],
            axis=1,
        )
        return cls(attributes, values, np.rint(counts).astype(np.int64))

    # -- use ---------------------------------------------------------------------------------------
    def apply(self, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Decision (True = object), certainty and coverage of each coded object."""
        k = self.encode(codes)
        return self.decision[k], self.certainty[k], self.covered[k]

    # -- measures (granvid.rough) ------------------------------------------------------------------
    def _classes(self) -> np.ndarray:
        return np.array(np.unravel_index(np.arange(self.counts.shape[0]), self.shape)).T

    def table(self) -> InformationTable:
        """The decision table of the distinct cases, as the book prints Tables 3.1-3.2: one row
        per (condition class, decision) that occurred, so an inconsistent class is two rows."""
        rows, dec = [], []
        for k, cond in enumerate(self._classes()):
            for j, name in enumerate(("B", "O")):
                if self.counts[k, j]:
                    rows.append([self.values[a][v] for a, v in enumerate(cond)])
                    dec.append(name)
        if not rows:
            raise ParameterError("the rule base has learnt nothing")
        return InformationTable(np.array(rows, dtype=object), self.attributes, decision=dec)

    def dependency(self) -> float:
        """``γ`` over the labelled objects (weighted by their counts): the share in classes
        whose objects all have one decision."""
        tot = self.counts.sum()
        consistent = (self.counts.min(axis=1) == 0) & self.covered
        return float(self.counts[consistent].sum() / tot) if tot else 0.0

    def reducts(self) -> list[frozenset[str]]:
        return self.table().reducts()

    def core(self) -> frozenset[str]:
        return self.table().core()

    def rules(self) -> list[DecisionRule]:
        """Every covered class's rule (:class:`granvid.rough.DecisionRule`: support, certainty,
        coverage, strength over the labelled objects), by decreasing support."""
        dec_tot, total = self.counts.sum(axis=0), max(int(self.counts.sum()), 1)
        classes = self._classes()
        out = []
        for k in np.flatnonzero(self.covered):
            j = int(self.decision[k])
            cond = {
                a: self.values[i][v] for i, (a, v) in enumerate(zip(self.attributes, classes[k]))
            }
            sup = int(self.counts[k, j])
            out.append(DecisionRule(cond, "BO"[j], sup, float(self.certainty[k]),
                                    sup / max(int(dec_tot[j]), 1), sup / total))  # fmt: skip
        return sorted(out, key=lambda r: -r.support)


def reduced_prb(codes: np.ndarray, depth: bool) -> tuple[np.ndarray, np.ndarray]:
    """The book's two reduced rules of PRB (SPEC §3.2) on coded pixels (``... × m``, the
    attribute order of :data:`granvid.track.nrbfg.tracker.PRB_ATTRIBUTES`): object when
    ``T_D = 1 ∧ (RGB_V = W ∨ D_V = W) ∧ Sp_L = W``, background when ``T_D = 0 ∧ (RGB_V = Ou
    ∨ D_V = Ou) ∧ Sp_L = Ou``. RGB-only video drops the D attributes (``T_D`` → ``T_RGB``).
    Returns (object, decided)."""
    c = np.asarray(codes)
    if depth:
        t, v, s = c[..., 1], (c[..., 2] == 1) | (c[..., 3] == 1), c[..., 4]
        v_out = (c[..., 2] == 0) | (c[..., 3] == 0)
    else:
        t, v, s = c[..., 0], c[..., 1] == 1, c[..., 2]
        v_out = c[..., 1] == 0
    obj = (t == 1) & v & (s == 1)
    bg = (t == 0) & v_out & (s == 0)
    return obj, obj | bg


@njit(cache=True)
def _relations(lab, region, comp, k, size, be, nb, out):  # pragma: no cover - compiled
    """One pass over the pixels for :func:`granule_relations`: each granule's share of pixels
    in the region gives NB / PB / Be, then CC for a granule that holds a whole piece of the
    region (every pixel of component ``c`` of ``comp``, ``1..k-1``, has that granule's label)
    and is not Be."""
    n = out.size
    hit = np.zeros(n, np.int64)
    first = np.full(k, -1, np.int64)
    single = np.ones(k, np.bool_)
    for i in range(lab.size):
        if not region[i]:
            continue
        g = lab[i]
        hit[g] += 1
        c = comp[i]
        if first[c] < 0:
            first[c] = g
        elif first[c] != g:
            single[c] = False
    for g in range(n):
        kappa = hit[g] / size[g] if size[g] > 0 else 0.0
        out[g] = 2 if kappa >= be else (0 if kappa < nb else 1)
    for c in range(1, k):
        if single[c] and first[c] >= 0 and out[first[c]] != 2:
            out[first[c]] = 3


def granule_relations(
    labels: np.ndarray,
    n: int,
    region: np.ndarray,
    be: float,
    nb: float,
    size: np.ndarray | None = None,
) -> np.ndarray:
    """Each granule's relation to a model region (SPEC §3.3): ``Be`` (code 2) when at least
    ``be`` of its pixels lie in ``region``, ``NB`` (0) below ``nb``, ``PB`` (1) between, and
    ``CC`` (3) when a connected piece of the region lies wholly inside the granule (the model's
    granule is contained in it) and it is not ``Be``. ``labels`` are the granule labels
    (``H × W``, ``0..n−1``); ``size``, their pixel counts, when known.

    >>> lab = np.array([[0, 0, 0, 1], [0, 0, 0, 1]])
    >>> region = np.array([[0, 1, 0, 1], [0, 0, 0, 1]], bool)
    >>> granule_relations(lab, 2, region, 0.9, 0.1).tolist()  # granule 0 holds a piece: CC
    [3, 2]
    """
    lab = np.ascontiguousarray(labels).ravel()
    r = np.ascontiguousarray(region, bool)
    size = np.bincount(lab, minlength=n) if size is None else size
    # BBDT: faster than OpenCV's default choice here; only which pixels share a piece matters
    k, comp = cv2.connectedComponentsWithAlgorithm(r.view(np.uint8), 8, cv2.CV_32S, cv2.CCL_BBDT)
    out = np.empty(n, np.int64)
    _relations(lab, r.ravel(), comp.ravel(), k, size, float(be), float(nb), out)
    return out
