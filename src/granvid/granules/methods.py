"""The granulations of the book (SPEC §1.4).

* :func:`windows` — equal ``m × n`` windows (Pal et al. 2005);
* :class:`Quadtree` / :func:`quadtree` — unequal quadtree blocks split while
  ``max − min > GrTh`` (book ch. 2);
* :class:`SpatioColor` / :func:`spatio_color` — seed-relative region growing in colour (Eq. 3.1),
  overlapping or not;
* :class:`SpatioTemporal` — 3-D granules over the τ stack with the adaptive ``Thr_t`` (Eq. 3.2–3.4);
* :func:`color_granules` — colour neighborhood granules (Eq. 3.5).

The classes keep scratch buffers between frames; the functions are one-shot conveniences.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from granvid.errors import ParameterError
from granvid.granules import _kernels as K
from granvid.granules.base import Granulation
from granvid.types import to_gray

__all__ = [
    "windows",
    "Quadtree",
    "quadtree",
    "quadtree_threshold",
    "SpatioColor",
    "spatio_color",
    "SpatioTemporal",
    "temporal_differences",
    "color_granules",
    "ColorGranules",
]


def _as_values(image: np.ndarray) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim == 2:
        img = img[..., None]
    if img.ndim != 3 or img.shape[0] == 0 or img.shape[1] == 0:
        raise ParameterError(f"expected an H×W or H×W×C image, got shape {np.shape(image)}")
    return np.ascontiguousarray(img.reshape(-1, img.shape[2]), dtype=np.float32)


def _check_gray(gray: np.ndarray) -> np.ndarray:
    g = np.asarray(gray)
    if g.ndim == 3:
        g = to_gray(g)
    if g.ndim != 2 or g.size == 0:
        raise ParameterError(f"expected a gray H×W image, got shape {np.shape(gray)}")
    return np.ascontiguousarray(g, dtype=np.float32)


# ------------------------------------------------------------------------------------------------
def windows(
    shape: tuple[int, int], m: int, n: int | None = None, *, image: np.ndarray | None = None
) -> Granulation:
    """Equal ``m × n`` windows (rows × columns) tiling an ``H × W`` image; edge windows are
    cropped. ``image`` (optional) gives the pixel values for :attr:`Granulation.mean`."""
    n = m if n is None else n
    if m < 1 or n < 1:
        raise ParameterError(f"window size must be >= 1, got {m}x{n}")
    H, W = int(shape[0]), int(shape[1])
    if H < 1 or W < 1:
        raise ParameterError(f"image shape must be positive, got {shape}")
    ncols = -(-W // n)
    rows = (np.arange(H) // m)[:, None]
    cols = (np.arange(W) // n)[None, :]
    labels = (rows * ncols + cols).astype(np.int32)
    nwin = int(labels[-1, -1]) + 1
    r0 = (np.arange(nwin) // ncols) * m
    c0 = (np.arange(nwin) % ncols) * n
    seeds = (r0 * W + c0).astype(np.int64)
    bbox = np.stack([c0, r0, np.minimum(c0 + n, W), np.minimum(r0 + m, H)], 1).astype(np.int32)
    vals = _as_values(image) if image is not None else None
    return Granulation(
        labels, nwin, seeds, values=vals, method="windows", params={"m": m, "n": n}, _bbox=bbox
    )


# ------------------------------------------------------------------------------------------------
def quadtree_threshold(gray: np.ndarray, rule: str = "half-iqr") -> float:
    """``GrTh`` of the quadtree split rule from the frame's gray distribution.

    ``"half-iqr"`` (default, SPEC §1.4.2): ``(Q3 − Q1)/2``; ``"mid-quartile"``: the paper's
    other reading, ``(Q1 + Q3)/2``.
    """
    q1, q3 = np.percentile(gray, [25, 75])
    if rule == "half-iqr":
        return float(q3 - q1) / 2.0
    if rule == "mid-quartile":
        return float(q1 + q3) / 2.0
    raise ParameterError(f"rule must be 'half-iqr' or 'mid-quartile', got {rule!r}")


@dataclass
class Quadtree:
    """Quadtree (unequal) granules: split a block into four while ``max − min > GrTh``
    (book ch. 2, SPEC §1.4.2).

    Parameters
    ----------
    min_block : int
        Smallest block side (**[decision]** default 2; 1 splits down to single pixels).
    rule : {"half-iqr", "mid-quartile"}
        How ``GrTh`` comes from the gray distribution (:func:`quadtree_threshold`).
    threshold : float, optional
        Fixed ``GrTh`` instead of the rule.

    The decomposition is meant to be made once per video (first frame) and reused: keep the
    returned :class:`Granulation` and call :meth:`Granulation.minmax` on later frames.
    """

    min_block: int = 2
    rule: str = "half-iqr"
    threshold: float | None = None

    def __post_init__(self) -> None:
        if self.min_block < 1:
            raise ParameterError(f"min_block must be >= 1, got {self.min_block}")
        if self.rule not in ("half-iqr", "mid-quartile"):
            raise ParameterError(f"rule must be 'half-iqr' or 'mid-quartile', got {self.rule!r}")

    def __call__(self, gray: np.ndarray) -> Granulation:
        g = _check_gray(gray)
        thr = self.threshold if self.threshold is not None else quadtree_threshold(g, self.rule)
        H, W = g.shape
        labels = np.empty((H, W), np.int32)
        cap = (H // self.min_block + 1) * (W // self.min_block + 1)
        bbox = np.empty((cap, 4), np.int32)
        n = K.quadtree_leaves(g, np.float32(thr), self.min_block, labels, bbox)
        bbox = bbox[:n].copy()
        seeds = (bbox[:, 1].astype(np.int64) * W + bbox[:, 0]).astype(np.int64)
        return Granulation(
            labels,
            int(n),
            seeds,
            values=g.reshape(-1, 1),
            method="quadtree",
            params={"threshold": thr, "min_block": self.min_block, "rule": self.rule},
            _bbox=bbox,
        )


def quadtree(
    gray: np.ndarray, *, min_block: int = 2, rule: str = "half-iqr", threshold: float | None = None
) -> Granulation:
    """One-shot :class:`Quadtree` decomposition of a gray image (RGB is converted)."""
    return Quadtree(min_block=min_block, rule=rule, threshold=threshold)(gray)


# ------------------------------------------------------------------------------------------------
class SpatioColor:
    """Spatio-color neighborhood granules (book Eq. 3.1, SPEC §1.4.3).

    Seeds are taken in raster order among pixels in no granule yet; a granule is the 4/8-connected
    region of pixels whose colour differs from the **seed's** colour by less than ``thr`` (L∞ over
    channels, **[decision]**). With ``overlap=True`` (the book's form, needed for overlapping
    cardinality) growth may pass through pixels already in other granules, so granules overlap;
    ``overlap=False`` gives one granule per pixel and is faster.

    Scratch buffers are kept between calls on images of one size.
    """

    def __init__(self, thr: float = 30.0, *, connectivity: int = 4, overlap: bool = False) -> None:
        if connectivity not in (4, 8):
            raise ParameterError(f"connectivity must be 4 or 8, got {connectivity}")
        if not thr > 0:
            raise ParameterError(f"thr must be > 0, got {thr}")
        self.thr, self.connectivity, self.overlap = float(thr), connectivity, overlap
        self._shape: tuple[int, int] | None = None

    def _buffers(self, H: int, W: int) -> None:
        if self._shape != (H, W):
            self._shape = (H, W)
            self._qy = np.empty(H * W, np.int32)
            self._qx = np.empty(H * W, np.int32)
            self._seeds = np.empty(H * W, np.int64)
            self._stamp = np.empty(H * W, np.int32)
            self._plab = np.empty((H + 2) * (W + 2), np.int32)
            self._imgp: np.ndarray | None = None
            self._stack: np.ndarray | None = None  # the 8-bit fill's ranges, made on first use
            self._capacity = 4 * H * W
            self._indptr = np.empty(H * W + 1, np.int64)

    def __call__(self, image: np.ndarray) -> Granulation:
        img = np.asarray(image)
        if not self.overlap and img.dtype == np.uint8 and img.ndim == 3 and img.size:
            vals = np.ascontiguousarray(img).reshape(-1, img.shape[2])  # 8-bit: no float copy
        else:
            vals = _as_values(img)
        H, W = img.shape[:2]
        self._buffers(H, W)
        labels = np.full(H * W, -1, np.int32)
        conn8 = self.connectivity == 8
        params = {"thr": self.thr, "connectivity": self.connectivity, "overlap": self.overlap}
        if not self.overlap:
            C = vals.shape[1]
            if self._imgp is None or self._imgp.dtype != vals.dtype or self._imgp.shape[1] != C:
                self._imgp = np.zeros(((H + 2) * (W + 2), C), vals.dtype)
            thr = np.float32(self.thr)
            if C == 3 and vals.dtype == np.uint8:  # a video frame: the run-by-run fill
                if self._stack is None:
                    self._stack = np.empty(4 * H * W + 4, np.int64)
                n = K.grow_color_crisp_rgb8(vals, H, W, thr, conn8, labels, self._stack,
                                            self._seeds, self._plab, self._imgp)  # fmt: skip
            else:
                n = K.grow_color_crisp(vals, H, W, thr, conn8, labels, self._qy, self._seeds,
                                       self._plab, self._imgp)  # fmt: skip
            return Granulation(
                labels.reshape(H, W),
                int(n),
                self._seeds[:n].copy(),
                values=vals,
                method="spatio-color",
                params=params,
            )
        while True:
            labels.fill(-1)
            self._stamp.fill(-1)
            pixels = np.empty(self._capacity, np.int32)
            n = K.grow_color_overlap(
                vals,
                H,
                W,
                np.float32(self.thr),
                conn8,
                labels,
                self._stamp,
                self._qy,
                self._qx,
                self._seeds,
                self._indptr,
                pixels,
            )
            if n >= 0:
                break
            self._capacity *= 2
        nnz = int(self._indptr[n])
        # next frame: room for 25 % more memberships than this one needed (no copy of pixels)
        self._capacity = max(self._capacity, int(1.25 * nnz) + H * W)
        return Granulation(
            labels.reshape(H, W),
            int(n),
            self._seeds[:n].copy(),
            indptr=self._indptr[: n + 1].copy(),
            pixels=pixels[:nnz],
            values=vals,
            method="spatio-color",
            params=params,
        )


def spatio_color(
    image: np.ndarray, thr: float = 30.0, *, connectivity: int = 4, overlap: bool = False
) -> Granulation:
    """One-shot :class:`SpatioColor` granulation."""
    return SpatioColor(thr, connectivity=connectivity, overlap=overlap)(image)


# ------------------------------------------------------------------------------------------------
def temporal_differences(current: np.ndarray, previous: list[np.ndarray]) -> np.ndarray:
    """``τ_p = |f_t − f_{t−p}|`` for ``p = 1..P`` (Eq. 3.2) as a ``P × H × W`` float32 stack;
    ``previous[0]`` is ``f_{t−1}``. Colour frames are converted to gray (book weights)."""
    cur = _check_gray(current)
    return np.stack([np.abs(cur - _check_gray(f)) for f in previous]).astype(np.float32)


class SpatioTemporal:
    """3-D spatio-temporal granules over the τ stack (book Eq. 3.2–3.4, SPEC §1.4.4).

    Feed frames with :meth:`update`; once ``P`` previous frames are held it returns the
    granulation of the ``P × H × W`` volume ``τ_p = |f_t − f_{t−p}|`` (region growing with
    ``|τ(x_j) − τ(x_i)| < Thr_t``, ``x_i`` the seed, connected in-plane and across ``p``).

    Adaptive ``Thr_t`` (SPEC §1.4.4): initially ``Thr_0 = 0.2 · max(τ_med)`` with
    ``τ_med = median_p τ_p``. Afterwards, per frame, with *moving* granules those whose mean τ is
    at least ``Thr_t``: if their count swings from the previous frame (relative change above
    ``swing`` and by at least 2) ``Thr_t *= 0.5``; else, if fewer than ``min_moving`` are found,
    ``Thr_t *= 1.5``. **[decision]** Read literally over *all* granules the rule runs away (a
    lower ``Thr_t`` makes more granules, which reads as a swing, which lowers ``Thr_t``…), so:
    counts are of moving granules, a count is compared only with one made at the same
    ``Thr_t`` (the baseline restarts after each change), and ``Thr_t`` stays within
    ``[Thr_0/4, 4·Thr_0]`` (and ≥ ``thr_min``). ``adapt=False`` keeps ``Thr_t`` fixed.
    """

    def __init__(
        self,
        P: int = 6,
        *,
        thr_t: float | None = None,
        adapt: bool = True,
        connectivity: int = 4,
        swing: float = 0.5,
        min_moving: int = 1,
        thr_min: float = 1.0,
    ) -> None:
        if P < 1:
            raise ParameterError(f"P must be >= 1, got {P}")
        if connectivity not in (4, 8):
            raise ParameterError(f"connectivity must be 4 or 8, got {connectivity}")
        if thr_t is not None and not thr_t > 0:
            raise ParameterError(f"thr_t must be > 0, got {thr_t}")
        self.P, self.adapt, self.connectivity = P, adapt, connectivity
        self.swing, self.min_moving, self.thr_min = swing, min_moving, thr_min
        self.thr_t = thr_t
        self._frames: deque[np.ndarray] = deque(maxlen=P + 1)
        self._last_n: int | None = None
        self._thr0: float | None = thr_t
        self._shape: tuple[int, ...] | None = None

    def granulate(self, tau: np.ndarray, thr_t: float) -> Granulation:
        """Granules of a given τ volume (``P × H × W``) at threshold ``thr_t``."""
        P, H, W = tau.shape
        if self._shape != tau.shape:
            self._shape = tau.shape
            self._qp = np.empty(P * H * W, np.int32)
            self._qy = np.empty(P * H * W, np.int32)
            self._qx = np.empty(P * H * W, np.int32)
            self._seeds = np.empty(P * H * W, np.int64)
        labels = np.full(P * H * W, -1, np.int32)
        flat = np.ascontiguousarray(tau, dtype=np.float32).ravel()
        n = K.grow_volume(
            flat,
            P,
            H,
            W,
            np.float32(thr_t),
            self.connectivity == 8,
            labels,
            self._qp,
            self._qy,
            self._qx,
            self._seeds,
        )
        return Granulation(
            labels.reshape(P, H, W),
            int(n),
            self._seeds[:n].copy(),
            values=flat.reshape(-1, 1),
            method="spatio-temporal",
            params={"thr_t": float(thr_t), "P": P, "connectivity": self.connectivity},
        )

    def update(self, frame: np.ndarray) -> Granulation | None:
        """Add a frame; returns the granulation of the newest τ stack, or ``None`` until ``P``
        previous frames are available."""
        g = _check_gray(frame)
        if np.may_share_memory(g, frame):  # kept for P frames: the caller may reuse its buffer
            g = g.copy()
        if self._frames and self._frames[-1].shape != g.shape:
            raise ParameterError(
                f"frame shape {g.shape} differs from the previous {self._frames[-1].shape}"
            )
        self._frames.append(g)
        if len(self._frames) <= self.P:
            return None
        frames = list(self._frames)
        tau = temporal_differences(frames[-1], frames[-2::-1])
        if self.thr_t is None:
            self.thr_t = max(0.2 * float(np.median(tau, axis=0).max()), self.thr_min)
        gran = self.granulate(tau, self.thr_t)
        if self.adapt:
            self._adapt(gran)
        return gran

    def _adapt(self, gran: Granulation) -> None:
        assert self.thr_t is not None
        if self._thr0 is None:
            self._thr0 = self.thr_t
        moving = int(np.count_nonzero(gran.mean[:, 0] >= self.thr_t))
        last = self._last_n
        new = self.thr_t
        if (
            last is not None
            and abs(moving - last) >= 2
            and abs(moving - last) > self.swing * max(last, 1)
        ):
            new = self.thr_t * 0.5
        elif moving < self.min_moving:
            new = self.thr_t * 1.5
        lo = max(self.thr_min, self._thr0 / 4.0)
        new = float(np.clip(new, lo, max(4.0 * self._thr0, lo)))
        self._last_n = moving if new == self.thr_t else None
        self.thr_t = new

    @property
    def moving_count(self) -> int | None:
        """Moving granules of the last frame compared at an unchanged ``Thr_t``."""
        return self._last_n


# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ColorGranules:
    """Colour neighborhood granules of a set of pixel colours (Eq. 3.5).

    ``bins[i, c]`` is the granule of pixel ``i`` in channel ``c``; ``seeds[c]`` the seed values
    of channel ``c``'s granules; ``labels[i]`` the joint granule (one id per distinct combination
    of channel granules).
    """

    bins: np.ndarray
    seeds: list[np.ndarray]
    labels: np.ndarray
    n: int


def color_granules(values: np.ndarray, thr_c: float = 5.0) -> ColorGranules:
    """Colour neighborhood granules ``ℵclr(c_i) = {c_j : Δ(c_i, c_j) ≤ Thr_c}`` (Eq. 3.5).

    Per channel (**[decision]** 1-D bins, SPEC §1.4.5): the smallest colour not yet in a granule
    seeds one holding every colour within ``thr_c`` above it; repeat. ``thr_c = 5`` is the book's
    default ("Weber's law"). ``values`` is ``N`` or ``N × C``.
    """
    raw = np.asarray(values)
    byte = raw.dtype == np.uint8  # 8-bit pixels: a 256-bin count replaces each channel's sort
    v = raw if byte else np.asarray(values, np.float32)
    if v.ndim == 1:
        v = v[:, None]
    if v.ndim != 2:
        raise ParameterError(f"values must be N or N×C, got shape {np.shape(values)}")
    if not thr_c >= 0:
        raise ParameterError(f"thr_c must be >= 0, got {thr_c}")
    bins = np.empty(v.shape, np.int32)
    seeds = []
    for c in range(v.shape[1]):
        if byte:
            present = np.flatnonzero(np.bincount(v[:, c], minlength=256))
            b, sd = K.greedy_bins_1d(present.astype(np.float32), np.float32(thr_c))
            lut = np.zeros(256, np.int32)
            lut[present] = b
            bins[:, c] = lut[v[:, c]]
        else:
            uniq, inv = np.unique(v[:, c], return_inverse=True)
            b, sd = K.greedy_bins_1d(uniq, np.float32(thr_c))
            bins[:, c] = b[inv.reshape(-1)]
        seeds.append(sd)
    if v.shape[0] == 0:
        return ColorGranules(bins, seeds, np.zeros(0, np.int32), 0)
    if v.shape[1] == 1:  # one channel: its bins are the joint granules, numbered 0..k-1
        labels = bins[:, 0].copy()
    else:  # one integer per combination of channel bins, numbered in row order as before
        code = np.ravel_multi_index(bins.T, [len(sd) for sd in seeds])
        _, labels = np.unique(code, return_inverse=True)
        labels = labels.reshape(-1).astype(np.int32)
    return ColorGranules(bins, seeds, labels, int(labels.max()) + 1)
