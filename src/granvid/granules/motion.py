"""Two-layer motion granules (book §7.3.1, Eqs. 7.1–7.4; SPEC §7.1 — the seed lost the
equations, so every reading below is a **[reconstruction]** with its switch).

Per frame ``t``, with ``f`` the gray frames:

* temporal values (Eq. 7.1) ``TV_p = |f_{t−p+1} − f_{t−p}|``, ``p = 1..P`` — consecutive pairs
  (``pairs="consecutive"``, default), or ``|f_t − f_{t−p}|`` (``pairs="reference"``);
  binarized ``τ_p = TV_p > th``;
* ``P`` (book §7.5.1): the smallest ``P ∈ [2, P_max]`` for which adding ``τ_{P+1}`` no longer
  changes the union of the binarized maps ("no longer changes" allows ``grow_tol``, a share
  of the union's pixels, default 0.5 %, so one noisy pixel is not growth), at least 3 (two
  displacements). **[decision]** computed and reported every frame (``P_rule``) but used only
  with ``adaptive_P=True``: the union stops growing exactly when the recent pairs stop
  changing — at a stop, a start or a reversal, when the motion retraces itself — so the rule
  shrinks the window to three pairs at the very frames whose history Algorithm 6 needs, and a
  stopped object vanishes before its stop is seen. For a continuous mover it gives
  ``P_max`` anyway (every older pair adds the trail). Default: ``P = P_max`` (6);
* ``Thr_t = thr_factor · median`` of the non-zero TV values (book: 0.3 × median TV_p).
  **[decision]** ``thr_source="changed"`` (default) takes the median over the pixels the
  binarized maps mark (``τ_p = 1``): with sensor noise nearly every TV value is non-zero and
  their median is the noise level; ``"nonzero"`` is the literal reading;
* first layer (Eq. 7.2): in each pair ``p``, 8-connected pixels with ``TV_p > Thr_t`` and
  ``|TV_p(x_j) − TV_p(x_i)| ≤ Thr_t`` (``x_i`` the seed) — compiled region growing.
  **[decision]** ``changed_only=True`` (default) also asks ``τ_p`` (``TV_p > th``): Thr_t is
  30 % of a typical change, which on real video (compression, waving trees, sensor noise)
  lets whole road surfaces into one granule; the points of the first layer are the points
  that *changed*. ``False`` is the literal reading;
* second layer (Eq. 7.3): first-layer granules sharing a pixel position in any two pairs form
  one motion granule (transitive closure): a tube in ``(x, y, p)`` whose slice ``p`` is what
  moved in pair ``p``. Granules smaller than ``min_size`` pixels (all slices) are dropped;
* reference points (Eq. 7.4): each slice's rounded centroid ``c(M^p)``; ``d_p = c(M^p) −
  c(M^{p+1})`` for ``p = 1..P−1``; an empty slice gives ``d_p = 0``.

:class:`MotionGranulator` keeps the last ``P_max + 1`` frames (bounded memory) and computes one
new difference per frame.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import cv2
import numpy as np

from granvid.errors import ParameterError
from granvid.granules import _kernels as K
from granvid.types import Box, to_gray

__all__ = ["MotionGranules", "MotionGranulator", "displacements", "choose_P"]


@dataclass
class MotionGranules:
    """The motion granules of one frame.

    ``count[m, p]``, ``centroid[m, p]`` (``y, x``, NaN for an empty slice) and
    ``slice_extents[m, p]`` describe slice ``p`` (pair ``p + 1`` of Eq. 7.1) of granule ``m``;
    ``size[m]`` is its pixel count over all slices and ``extents[m]`` its extent over all
    slices. Extents are the kernels' ``[x0, y0, x1, y1)`` pixel ranges (``x1``, ``y1``
    exclusive, as :attr:`granvid.granules.Granulation.bbox`); :meth:`boxes` gives them in the
    box convention of every public result (``x, y, w, h``, :class:`~granvid.types.Box`).
    ``labels`` (``P × H × W`` int32, −1 outside) are the first-layer granules and
    ``motion_of[g]`` their motion granule (−1 for a dropped one); ``tau`` the binarized maps.
    """

    P: int
    thr_t: float
    count: np.ndarray
    centroid: np.ndarray
    slice_extents: np.ndarray
    size: np.ndarray
    extents: np.ndarray
    labels: np.ndarray
    motion_of: np.ndarray
    tau: np.ndarray | None = None  # P × H × W binarized TV (τ_p), when computed by update()
    P_rule: int = 0  # the P of the book's rule (used only with adaptive_P)

    def __len__(self) -> int:
        return int(self.size.size)

    def boxes(self) -> list[Box]:
        """Each granule's extent over all slices as a :class:`~granvid.types.Box`."""
        return [Box(x0, y0, x1 - x0, y1 - y0) for x0, y0, x1, y1 in self.extents.tolist()]

    def mask(self, m: int | np.ndarray, p: int | None = None) -> np.ndarray:
        """Pixels of granule(s) ``m`` in slice ``p`` (all slices when ``None``), H × W bool."""
        sel = np.isin(self.motion_of, np.atleast_1d(m))
        lab = self.labels if p is None else self.labels[p : p + 1]
        hit = np.zeros(lab.shape, bool)
        ok = lab >= 0
        hit[ok] = sel[lab[ok]]
        return hit.any(axis=0)


def displacements(centroid: np.ndarray) -> np.ndarray:
    """Signed integer displacements ``d_p = c(M^p) − c(M^{p+1})`` (Eq. 7.4) from ``P × 2``
    slice centroids (NaN = empty slice); a pair touching an empty slice gives 0. Returns
    ``(P − 1) × 2`` int (``dy, dx``)."""
    c = np.rint(np.asarray(centroid, np.float64))
    d = c[:-1] - c[1:]
    d[~np.isfinite(d)] = 0
    return d.astype(np.int64)


def choose_P(tau: np.ndarray, *, p_min: int = 2, grow_tol: float = 0.005) -> int:
    """Smallest ``P`` (≥ ``p_min``) for which adding ``τ_{P+1}`` no longer grows the union of
    the binarized maps ``tau`` (``P_max × H × W`` bool) by more than ``grow_tol`` of it."""
    pmax = tau.shape[0]
    if pmax <= p_min:
        return pmax
    union = np.logical_or.reduce(tau[:p_min], axis=0)
    n = np.count_nonzero(union)  # (a bool .sum() converts to integers first: 5× slower)
    for P in range(p_min, pmax):
        union |= tau[P]
        m = np.count_nonzero(union)
        if m - n <= grow_tol * max(n, 1):
            return P
        n = m
    return pmax


class MotionGranulator:
    """Stream frames through :meth:`update`; see the module docstring for every step."""

    def __init__(
        self,
        *,
        P_max: int = 6,
        th: float = 15.0,
        thr_factor: float = 0.3,
        thr_source: str = "changed",
        pairs: str = "consecutive",
        grow_tol: float = 0.005,
        min_size: int = 15,
        adaptive_P: bool = False,
        changed_only: bool = True,
    ) -> None:
        if P_max < 3:
            raise ParameterError(f"P_max must be >= 3 (two displacements), got {P_max}")
        if not th > 0 or not thr_factor > 0:
            raise ParameterError("th and thr_factor must be > 0")
        if thr_source not in ("changed", "nonzero"):
            raise ParameterError(f"thr_source must be 'changed' or 'nonzero', got {thr_source!r}")
        if pairs not in ("consecutive", "reference"):
            raise ParameterError(f"pairs must be 'consecutive' or 'reference', got {pairs!r}")
        if min_size < 1:
            raise ParameterError(f"min_size must be >= 1, got {min_size}")
        self.P_max, self.th, self.thr_factor = P_max, th, thr_factor
        self.thr_source, self.pairs, self.grow_tol = thr_source, pairs, grow_tol
        self.min_size, self.adaptive_P, self.changed_only = min_size, adaptive_P, changed_only
        self._frames: deque[np.ndarray] = deque(maxlen=P_max + 1)
        self._n_pairs = 0
        self._shape: tuple[int, int] | None = None
        self._labels: np.ndarray | None = None  # pair buffers, allocated by the first frame
        self._stats = np.empty((4096, 7), np.int64)  # per first-layer granule; doubled if short

    @property
    def ready(self) -> bool:
        """Enough frames for ``P = 3`` pairs (two displacements)."""
        return len(self._frames) >= 4

    def reset(self) -> None:
        self._frames.clear()
        self._n_pairs = 0

    def _alloc(self, H: int, W: int) -> None:
        P = self.P_max
        self._tv = np.zeros((P, H, W), np.float32)  # TV_p, most recent pair first
        self._tau = np.zeros((P, H, W), bool)
        self._hist = np.zeros((P, 256), np.int64)  # histogram of each pair's TV (see update)
        self._labels = np.empty(P * H * W, np.int32)
        self._layer = np.empty(P * H * W, np.int32)
        self._qy = np.empty(H * W + 1, np.int32)  # the growth's queue (grow_motion_layers)
        self._qx = np.empty(H * W + 1, np.int32)

    def update(self, frame: np.ndarray) -> MotionGranules | None:
        """Add a frame (RGB or gray); the motion granules once 4 frames are held, else None.

        Gray levels are rounded to integers, so TV values are integers 0..255 and the median of
        Thr_t comes exactly from per-pair histograms kept with the pairs (one new pair per frame
        for consecutive pairs). The returned ``labels`` and ``tau`` live in buffers reused by
        the next call.
        """
        g = _gray_levels(np.asarray(frame))
        if g.ndim != 2 or g.size == 0:
            raise ParameterError(f"expected an H×W(×3) frame, got shape {np.shape(frame)}")
        if self._shape is not None and g.shape != self._shape:
            raise ParameterError(f"frame size changed from {self._shape} to {g.shape}")
        if self._shape is None:
            self._alloc(*g.shape)
        self._shape = g.shape
        if self._frames:
            self._push(g)
        self._frames.appendleft(g)
        if not self.ready:
            return None
        n = self._n_pairs
        tv, tau = self._tv[:n], self._tau[:n]
        p_rule = max(choose_P(tau, grow_tol=self.grow_tol), 3)
        P = p_rule if self.adaptive_P else n
        tv, tau = tv[:P], tau[:P]
        hist = self._hist[:P].sum(axis=0)
        if self.thr_source == "nonzero":
            hist = np.bincount(tv.astype(np.int64).ravel(), minlength=256)
            hist[0] = 0
        thr_t = self.thr_factor * _hist_median(hist) if hist.sum() else float("inf")
        out = self.granulate(tv, thr_t)
        out.tau, out.P_rule = tau, p_rule
        return out

    def _push(self, g: np.ndarray) -> None:
        """Shift the pair buffers by one and fill pair 1 (``|f_t − f_{t−1}|``; for
        ``pairs="reference"`` every pair is recomputed against ``f_t``)."""
        self._tv[1:] = self._tv[:-1]
        self._tau[1:] = self._tau[:-1]
        self._hist[1:] = self._hist[:-1]
        self._n_pairs = min(self._n_pairs + 1, self.P_max)
        prev = list(self._frames)
        fill = range(self._n_pairs) if self.pairs == "reference" else range(1)
        for p in fill:
            np.abs(g - prev[p], out=self._tv[p])
            np.greater(self._tv[p], self.th, out=self._tau[p])
            self._hist[p] = np.bincount(self._tv[p][self._tau[p]].astype(np.int64), minlength=256)[
                :256
            ]

    def granulate(self, tv: np.ndarray, thr_t: float) -> MotionGranules:
        """Both layers over a given ``P × H × W`` TV stack at threshold ``thr_t``."""
        P, H, W = tv.shape
        flat = np.ascontiguousarray(tv, np.float32).ravel()
        buf = self._labels
        if buf is not None and buf.size >= P * H * W and self._qy.size == H * W + 1:
            labels, layer, qy, qx = buf[: P * H * W], self._layer, self._qy, self._qx
        else:  # a stack given directly, not through update()
            labels, layer = np.empty(P * H * W, np.int32), np.empty(P * H * W, np.int32)
            qy, qx = np.empty(H * W + 1, np.int32), np.empty(H * W + 1, np.int32)
        labels.fill(-1)
        empty = np.zeros((0, P), np.int64)
        if not np.isfinite(thr_t):
            return MotionGranules(
                P, thr_t, empty, np.zeros((0, P, 2)), np.zeros((0, P, 4), np.int64),
                np.zeros(0, np.int64), np.zeros((0, 4), np.int64),
                labels.reshape(P, H, W), np.zeros(0, np.int32),
            )  # fmt: skip
        low = np.float32(max(thr_t, self.th) if self.changed_only else thr_t)
        while True:
            st = self._stats
            n = K.grow_motion_layers(
                flat, P, H, W, np.float32(thr_t), low, labels, layer, qy, qx, st
            )
            if n >= 0:
                break
            self._stats = np.empty((2 * st.shape[0], 7), np.int64)  # more granules than rows
            labels.fill(-1)
        motion_of = np.empty(n, np.int32)
        m = K.merge_motion_layers(labels, P, H * W, n, motion_of) if n else 0
        count, sy, sx, bb = K.motion_layer_stats(motion_of, layer[:n], st[:n], m, P, H, W)
        size = count.sum(axis=1)
        keep = np.flatnonzero(size >= self.min_size)
        remap = np.full(max(m, 1), -1, np.int32)
        remap[keep] = np.arange(keep.size, dtype=np.int32)
        motion_of = remap[motion_of] if n else motion_of
        count, sy, sx, bb, size = count[keep], sy[keep], sx[keep], bb[keep], size[keep]
        with np.errstate(invalid="ignore", divide="ignore"):
            cen = np.stack([sy / count, sx / count], axis=-1)
        cen[count == 0] = np.nan
        big = np.where(count[..., None] > 0, bb, [W, H, 0, 0])
        box = np.stack(
            [big[..., 0].min(1), big[..., 1].min(1), big[..., 2].max(1), big[..., 3].max(1)],
            axis=1,
        ) if keep.size else np.zeros((0, 4), np.int64)  # fmt: skip
        return MotionGranules(
            P, thr_t, count, cen, bb, size, box, labels.reshape(P, H, W), motion_of
        )


def _hist_median(hist: np.ndarray) -> float:
    """The median (``np.median``'s convention) of the integers counted by ``hist``."""
    c = np.cumsum(hist)
    n = int(c[-1])
    lo = int(np.searchsorted(c, (n - 1) // 2 + 1))
    hi = int(np.searchsorted(c, n // 2 + 1))
    return 0.5 * (lo + hi)


_BOOK_WEIGHTS = np.array([[0.3, 0.59, 0.11]], np.float32)


def _gray_levels(frame: np.ndarray) -> np.ndarray:
    """Integer gray levels (as float32) with the book's weights (:func:`granvid.types.to_gray`,
    rounded); uint8 RGB goes through one OpenCV pass."""
    if frame.ndim == 3 and frame.dtype == np.uint8 and frame.shape[2] == 3:
        return cv2.transform(frame, _BOOK_WEIGHTS).astype(np.float32)
    return np.rint(np.asarray(to_gray(frame), np.float32))
