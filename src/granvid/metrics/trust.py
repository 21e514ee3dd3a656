"""Trustability without ground truth (book ch. 5, SPEC §5.1–5.2).

Each index compares what a tracker found in frame ``t`` — the region ``ROI_t`` (a mask or a
box) — with the target model ``TMod`` (the object's pixels in the previous frame), or checks a
depth segment against the depth edges. None needs ground truth.

RGB (Pal & Chakraborty 2013):

* :func:`k_index` — rough-set dependency ``k = γ_TMod(ROI_t) = |POS| / |U|``, ``U = TMod ∪
  ROI_t`` (elements of both, as pixels). The condition attribute is a pixel's colour granule:
  Eq. 3.5's colour neighborhood granules (``thr_c`` 5, per channel, over the pixels of ``U``;
  ``granules="grid"``: fixed bins of ``bin_width``, the reading before). **[decision]** SPEC
  §5.1's "in the positive region when its colour granule occurs only on the object side" is
  read as: an element is in ``POS`` when its colour granule occurs in both TMod and ROI_t — the
  part of the tracked object the model explains and the part of the model found again
  (``positive="shared"``); so ``k = 0`` when the colours are disjoint and 1 when they are the
  same. ``positive="model"`` is the reading before, which put every TMod pixel in ``POS``, so
  that ``k ≥ |TMod| / |U|`` (about 0.5) even with disjoint colours. Higher is better.
* :func:`f_index` — ``f = (1/F) Σ_i Dist(M_i, N_i)``: for each of the ``F`` pixel colours ``M_i``
  of ``ROI_t`` the Euclidean RGB distance to the nearest colour ``N_i`` of TMod. Lower is better.
* :func:`b_index` — ``b = 1 − Σ_j sqrt(p_j q_j)`` (Bhattacharyya) over *unequal* bins whose widths
  follow TMod's occurrences: **[decision]** per channel, ``n_bins`` equal-frequency bins of TMod,
  the three channels' coefficients averaged. Lower is better.

Not the book's, added because the three above compare consecutive boxes only, so a tracker that
sits consistently on the wrong thing looks trustworthy (issue "Evidence", item 3;
``docs/results/ch5.md``):

* :func:`support_index` — ``s = |ROI_t ∩ FG_t| / |ROI_t|``, the share of the tracked region
  that the granular foreground (:class:`~granvid.segment.granular.GranularSegmenter`, the
  project's best measured foreground) finds moving. A box left on the road or on a wall has
  ``s ≈ 0``. Higher is better; ``TrustScorer(support=True)`` adds it, flags ``s < s_min`` and
  adds the combination ``ks = k · [s ≥ s_min]`` (the book's k where the box holds motion, 0
  where it holds none), which ranks the trackers in their IoU order on TUD-Campus and CDnet
  highway (``s_min`` 0.05; on the highway also at 0.1) and puts KCF, stuck on the road, last
  on OTB Crossing, where k alone ranks it first.

Depth (Pal & Chakraborty 2017):

* :func:`ed_index` (Eq. 5.7–5.8) — for each edge pixel ``e`` of the foreground segment ``FS``, in a
  ``w × w`` window: ``FP`` = window pixels in FS farther than ``e``, ``FN`` = window pixels outside
  FS at least as near as ``e``; ``ED = mean_e (FN + FP)/(w·w)``. IR (nearer = brighter) and
  Kinect (nearer = smaller) conventions flip the comparisons. Lower is better.
* :func:`aleph_i_index` (Eq. 5.9–5.11) — over spatio-temporal granules of ``τ_med``: ``d =
  mean / maxdev`` of the object's and the background's granule values, ``ℵI = d_b / d_o``.
  Higher means worse.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from granvid.errors import ParameterError
from granvid.types import Box

__all__ = [
    "k_index",
    "f_index",
    "b_index",
    "ed_index",
    "aleph_i_index",
    "support_index",
    "region_pixels",
    "TrustScorer",
]


def region_pixels(image: np.ndarray, region: np.ndarray | Box) -> np.ndarray:
    """The ``N × C`` pixel values of ``region`` (a boolean mask or a :class:`Box`)."""
    img = np.asarray(image)
    if img.ndim == 2:
        img = img[..., None]
    if isinstance(region, Box):
        rs, cs = region.pixel_slices(img.shape[1], img.shape[0])
        return img[rs, cs].reshape(-1, img.shape[2])
    m = np.asarray(region, bool)
    if m.shape != img.shape[:2]:
        raise ParameterError(f"region mask {m.shape} does not match image {img.shape[:2]}")
    return img[m]


def _pair(model_px: np.ndarray, roi_px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    m = np.asarray(model_px, np.float64)
    r = np.asarray(roi_px, np.float64)
    if m.ndim == 1:
        m = m[:, None]
    if r.ndim == 1:
        r = r[:, None]
    if m.shape[0] == 0 or r.shape[0] == 0:
        raise ParameterError("target model and tracked region must both have pixels")
    if m.shape[1] != r.shape[1]:
        raise ParameterError(f"model has {m.shape[1]} channels, region {r.shape[1]}")
    return m, r


def k_index(
    model_px: np.ndarray,
    roi_px: np.ndarray,
    *,
    granules: str = "color",
    thr_c: float = 5.0,
    bin_width: float = 8.0,
    positive: str = "shared",
) -> float:
    """``k = |POS_TMod(ROI_t)| / |TMod ∪ ROI_t|`` over colour granules (module docstring).

    >>> a, b, c = [10, 10, 10], [200, 0, 0], [10, 10, 40]
    >>> k_index(np.array([a, a, b]), np.array([a, c]))  # a is on both sides: 3 of 5 elements
    0.6
    >>> k_index(np.array([a, a, b]), np.array([a, c]), positive="model", granules="grid")
    0.8
    """
    from granvid.granules.methods import color_granules

    m, r = _pair(model_px, roi_px)
    if granules not in ("color", "grid") or positive not in ("shared", "model"):
        raise ParameterError("granules must be 'color' or 'grid', positive 'shared' or 'model'")
    if not bin_width > 0 or not thr_c >= 0:
        raise ParameterError(f"need bin_width > 0 and thr_c >= 0, got {bin_width}, {thr_c}")
    if granules == "color":  # 8-bit pixels stay 8-bit: color_granules counts instead of sorting
        both = (np.concatenate([model_px, roi_px])
                if np.asarray(model_px).dtype == np.asarray(roi_px).dtype == np.uint8
                else np.concatenate([m, r]))  # fmt: skip
        lab = color_granules(both.reshape(len(m) + len(r), -1), thr_c).labels
    else:
        q = np.floor(np.concatenate([m, r]) / bin_width).astype(np.int64)
        lab = np.ravel_multi_index(q.T, (int(256 // bin_width) + 2,) * m.shape[1], mode="clip")
    lm, lr = lab[: m.shape[0]], lab[m.shape[0] :]
    in_r = np.isin(lr, lm)  # ROI elements whose granule occurs in TMod
    if positive == "model":
        pos = m.shape[0] + np.count_nonzero(in_r)
    else:
        pos = np.count_nonzero(np.isin(lm, lr)) + np.count_nonzero(in_r)
    return float(pos / (m.shape[0] + r.shape[0]))


def _is_8bit(x: np.ndarray) -> bool:
    """Whole numbers in 0..255 (8-bit pixels, whatever the dtype; uint8 needs no scan)."""
    return x.dtype == np.uint8 or bool(
        x.size and x.min() >= 0 and x.max() <= 255 and np.all(x == np.round(x))
    )


def _codes(x: np.ndarray) -> np.ndarray:
    """One integer per 8-bit colour (rows of ≤ 3 channels); their order is the rows' order."""
    code = np.zeros(x.shape[0], np.int64)
    for c in range(x.shape[1]):
        code = code * 256 + x[:, c].astype(np.int64)
    return code


def _colours(code: np.ndarray, C: int) -> np.ndarray:
    """The rows (floats) of :func:`_codes`."""
    rows = np.empty((code.size, C))
    for c in range(C - 1, -1, -1):
        code, rows[:, c] = np.divmod(code, 256)
    return rows


def f_index(model_px: np.ndarray, roi_px: np.ndarray) -> float:
    """Mean distance from each region colour to its nearest model colour (lower is better)."""
    eight = _is_8bit(np.asarray(model_px)) and _is_8bit(np.asarray(roi_px))  # before floats
    m, r = _pair(model_px, roi_px)
    C = m.shape[1]
    if C > 3 or not eight:
        d, _ = cKDTree(np.unique(m, axis=0)).query(r, k=1)
        return float(np.mean(d))
    # 8-bit colours: a region colour the model holds is at distance 0; the others are looked up
    # once per distinct colour
    model = np.sort(_codes(m))
    model = model[np.concatenate(([True], model[1:] != model[:-1]))]  # distinct, sorted
    code = _codes(r)
    d = np.zeros(r.shape[0])
    miss = model[np.minimum(np.searchsorted(model, code), model.size - 1)] != code
    if miss.any():
        lacking, inv = np.unique(code[miss], return_inverse=True)
        d[miss] = cKDTree(_colours(model, C)).query(_colours(lacking, C), k=1)[0][inv.ravel()]
    return float(np.mean(d))


def _below(x: np.ndarray) -> np.ndarray:
    """``below[k] = #(x < k)``, ``k = 0..256``, of whole numbers ``x`` in 0..255."""
    return np.concatenate(([0], np.cumsum(np.bincount(x.astype(np.int64), minlength=256))))


def b_index(model_px: np.ndarray, roi_px: np.ndarray, *, n_bins: int = 16) -> float:
    """Bhattacharyya distance over equal-frequency bins of the model (lower is better)."""
    eight = _is_8bit(np.asarray(model_px)) and _is_8bit(np.asarray(roi_px))  # before floats
    m, r = _pair(model_px, roi_px)
    if n_bins < 2:
        raise ParameterError(f"n_bins must be >= 2, got {n_bins}")
    coeffs = []
    quantiles = np.quantile(m, np.linspace(0, 1, n_bins + 1), axis=0)
    for c in range(m.shape[1]):
        edges = np.unique(quantiles[:, c])
        if edges.size < 2:  # a constant channel: one bin holding the model's value
            p = np.array([1.0])
            q = np.array([np.mean(r[:, c] == edges[0])])
        elif eight:  # np.histogram's counts from the 256 value counts: #(x < e) = #(x < ⌈e⌉)
            k = np.clip(np.ceil(edges), 0, 256).astype(np.int64)
            k[0], k[-1] = 0, 256
            p = np.diff(_below(m[:, c])[k]) / m.shape[0]
            q = np.diff(_below(r[:, c])[k]) / r.shape[0]
        else:
            edges[0], edges[-1] = -np.inf, np.inf
            p = np.histogram(m[:, c], edges)[0] / m.shape[0]
            q = np.histogram(r[:, c], edges)[0] / r.shape[0]
        coeffs.append(np.sum(np.sqrt(p * q)))
    return float(1.0 - np.mean(coeffs))


@njit(cache=True)
def _ed(depth, fs, ys, xs, half, near_is_small):  # pragma: no cover - compiled
    H, W = depth.shape
    total = 0.0
    w = 2 * half + 1
    for k in range(ys.size):
        y, x = ys[k], xs[k]
        e = depth[y, x]
        bad = 0
        for yy in range(y - half, y + half + 1):
            for xx in range(x - half, x + half + 1):
                if yy < 0 or yy >= H or xx < 0 or xx >= W:
                    continue
                v = depth[yy, xx]
                if fs[yy, xx]:
                    farther = v > e if near_is_small else v < e
                    if farther:
                        bad += 1
                else:
                    as_near = v <= e if near_is_small else v >= e
                    if as_near:
                        bad += 1
        total += bad / (w * w)
    return total / ys.size if ys.size else 0.0


def ed_index(
    depth: np.ndarray, segment: np.ndarray, *, window: int = 5, convention: str = "kinect"
) -> float:
    """ED index of a foreground segment on a depth map (Eq. 5.7–5.8; lower is better).

    ``convention``: ``"kinect"`` (nearer = smaller values) or ``"ir"`` (nearer = brighter).
    Edge pixels are segment pixels with a 4-neighbour outside the segment.
    """
    if convention not in ("kinect", "ir"):
        raise ParameterError(f"convention must be 'kinect' or 'ir', got {convention!r}")
    if window < 1 or window % 2 == 0:
        raise ParameterError(f"window must be an odd number >= 1, got {window}")
    d = np.asarray(depth, np.float64)
    fs = np.asarray(segment, bool)
    if d.shape != fs.shape:
        raise ParameterError(f"depth {d.shape} and segment {fs.shape} differ")
    pad = np.pad(fs, 1, constant_values=False)
    inner = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
    ys, xs = np.nonzero(fs & ~inner)
    if ys.size == 0:
        raise ParameterError("the segment is empty: no edge to score")
    return float(
        _ed(d, fs, ys.astype(np.int64), xs.astype(np.int64), window // 2, convention == "kinect")
    )


def aleph_i_index(
    frames: list[np.ndarray],
    segment: np.ndarray,
    *,
    thr_t: float | None = None,
    floor: float = 1.0,
    weight: str = "pixels",
) -> float:
    """ℵI index (Eq. 5.9–5.11) of a foreground segment over the last frames (``frames[-1]`` is
    the current one; at least two). Higher means worse.

    ``τ_med = median_p |f_t − f_{t−p}|`` is granulated (spatio-temporal granules, one layer, Eq.
    3.4). **[decision]** ``weight="pixels"`` (default): every pixel carries its granule's value,
    ``O_I`` the segment's pixels, ``B_I`` the rest's, so a granule weighs by its size.
    ``weight="granules"`` is SPEC §5.2 to the letter, one value per granule (object granules:
    at least half their pixels in the segment): on the synthetic ``noise`` scene its many small
    noise granules swamp ``B_I`` and the index prefers a static patch to the walker (0.13
    against 0.40), where the pixel weighting ranks them right (0.32 against 0.18; a test pins
    both). ``d = mean / (maxdev + floor)`` and ``ℵI = d_b / d_o``.
    **[decision]** ``floor`` (1 gray level, the quantisation step) keeps ``d`` defined on a still
    background, whose values are all equal (the book's ``mean / maxdev`` is then 0/0).
    """
    from granvid.granules import SpatioTemporal, temporal_differences

    if len(frames) < 2:
        raise ParameterError("ℵI needs the current frame and at least one previous frame")
    if not floor > 0:
        raise ParameterError(f"floor must be > 0, got {floor}")
    fs = np.asarray(segment, bool)
    tau = temporal_differences(frames[-1], list(frames[-2::-1]))
    tmed = np.median(tau, axis=0)[None]
    if fs.shape != tmed.shape[1:]:
        raise ParameterError(f"segment {fs.shape} does not match frames {tmed.shape[1:]}")
    if not fs.any() or fs.all():
        raise ParameterError("ℵI needs both object and background pixels")
    thr = thr_t if thr_t is not None else max(0.2 * float(tmed.max()), 1.0)
    if weight not in ("granules", "pixels"):
        raise ParameterError(f"weight must be 'granules' or 'pixels', got {weight!r}")
    g = SpatioTemporal(1, adapt=False).granulate(tmed, thr)
    value = g.mean[:, 0]

    def d(v: np.ndarray) -> float:
        return float(v.mean() / (np.abs(v - v.mean()).max() + floor))

    if weight == "pixels":
        per_pixel = value[g.labels[0]]
        do, db = d(per_pixel[fs]), d(per_pixel[~fs])
    else:
        lab = g.labels[0].ravel()
        share = np.bincount(lab, fs.ravel(), g.n) / np.maximum(np.bincount(lab, None, g.n), 1)
        obj = share >= 0.5
        if not obj.any():
            obj = share > 0
        if obj.all():
            obj = share >= share.max()
        do, db = d(value[obj]), d(value[~obj])
    return db / do if do > 0 else float("inf")


def support_index(foreground: np.ndarray, region: np.ndarray | Box) -> float:
    """``s = |ROI_t ∩ FG_t| / |ROI_t|`` (module docstring): the share of the region's pixels
    (a box or a mask) in the foreground mask; 0 for an empty region.

    >>> fg = np.zeros((4, 4), bool)
    >>> fg[:2, :2] = True
    >>> support_index(fg, Box(0, 0, 2, 4)), support_index(fg, Box(2, 2, 2, 2))
    (0.5, 0.0)
    """
    fg = np.asarray(foreground, bool)
    if fg.ndim != 2:
        raise ParameterError(f"the foreground must be an H × W mask, got shape {fg.shape}")
    px = region_pixels(fg, region)
    return float(px.mean()) if px.size else 0.0


class TrustScorer:
    """Per-frame k, f, b of tracks without ground truth (book Figs. 5.5–5.8).

    Feed ``update(image, {id: box})`` frame by frame; for every id present in the previous
    frame too, the target model is its previous box's pixels and the tracked region its box now.
    Returns the rows ``{"id", "k", "f", "b", "flagged"}`` of the frame; a row is flagged when
    ``k < k_min``, ``f > f_max`` or ``b > b_max``. With ``support`` every frame also goes through
    a :class:`~granvid.segment.granular.GranularSegmenter` (so it must see every frame, in
    order), rows get ``s`` (:func:`support_index`) and ``ks = k · [s ≥ s_min]``, and are flagged
    when ``s < s_min`` too.
    """

    def __init__(
        self,
        *,
        k_min: float = 0.7,
        f_max: float = 25.0,
        b_max: float = 0.5,
        support: bool = False,
        s_min: float = 0.1,
    ) -> None:
        if not 0 <= s_min <= 1:
            raise ParameterError(f"s_min must lie in 0..1, got {s_min}")
        self.k_min, self.f_max, self.b_max, self.s_min = k_min, f_max, b_max, s_min
        self._prev: tuple[np.ndarray, dict[int, Box]] | None = None
        self._seg = None
        if support:
            from granvid.segment.granular import GranularSegmenter

            self._seg = GranularSegmenter()

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """With ``support``, the segmenter's background starts at the median of ``images``
        (the first frames of a file, :meth:`~granvid.segment.granular.GranularSegmenter.prime`),
        as the trackers' do; without it there is nothing to prime (False)."""
        return self._seg.prime(images) if self._seg is not None else False

    def update(self, image: np.ndarray, boxes: dict[int, Box]) -> list[dict[str, float]]:
        rows = []
        fg = self._seg.apply(image) if self._seg is not None else None
        if self._prev is not None:
            prev_img, prev_boxes = self._prev
            for i, box in boxes.items():
                if i not in prev_boxes:
                    continue
                model = region_pixels(prev_img, prev_boxes[i])
                roi = region_pixels(image, box)
                if model.shape[0] == 0 or roi.shape[0] == 0:
                    continue
                k, f, b = k_index(model, roi), f_index(model, roi), b_index(model, roi)
                row = {"id": i, "k": k, "f": f, "b": b,
                       "flagged": k < self.k_min or f > self.f_max or b > self.b_max}  # fmt: skip
                if fg is not None:
                    row["s"] = support_index(fg, box)
                    row["ks"] = k if row["s"] >= self.s_min else 0.0
                    row["flagged"] = row["flagged"] or row["s"] < self.s_min
                rows.append(row)
        self._prev = (image.copy(), dict(boxes))  # the caller may reuse its frame buffer
        return rows
