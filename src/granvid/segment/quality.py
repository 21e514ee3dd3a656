"""Segmentation quality without ground truth (book Eq. 2.10–2.11)."""

from __future__ import annotations

import numpy as np

from granvid.errors import ParameterError

__all__ = ["beta_index", "davies_bouldin"]


def _classes(image: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    img = np.asarray(image, np.float64)
    lab = np.asarray(labels)
    if lab.dtype == bool:
        lab = lab.astype(np.int64)
    if img.shape != lab.shape:
        raise ParameterError(f"image {img.shape} and labels {lab.shape} differ in shape")
    return img.ravel(), lab.ravel().astype(np.int64)


def beta_index(image: np.ndarray, labels: np.ndarray) -> float:
    """β index (Pal et al. 2000; book Eq. 2.10): total over within-class variation,
    ``β = Σ_i Σ_j (I_ij − Ī)² / Σ_i Σ_j (I_ij − Ī_i)²`` — higher is better. ``inf`` when every
    class is constant."""
    x, lab = _classes(image, labels)
    k = lab.max() + 1 if lab.size else 0
    cnt = np.bincount(lab, minlength=k)
    means = np.bincount(lab, weights=x, minlength=k) / np.maximum(cnt, 1)
    within = float(((x - means[lab]) ** 2).sum())
    total = float(((x - x.mean()) ** 2).sum())
    return total / within if within > 0 else float("inf")


def davies_bouldin(image: np.ndarray, labels: np.ndarray, *, scatter: str = "variance") -> float:
    """Davies–Bouldin index over the segments (book Eq. 2.11) — lower is better.

    ``DB = (1/C) Σ_i max_{j≠i} (S_i + S_j) / |c_i − c_j|`` with ``c_i`` the mean gray level of
    segment ``i`` and ``S_i`` its scatter: the book's "S(.) represents the variance"
    (``scatter="variance"``, the default), or ``"mad"``, the mean absolute deviation from
    ``c_i`` (Davies & Bouldin's ``q = 1``, the reading before). Segments that are empty are
    ignored; fewer than two segments give ``nan``.

    >>> img, lab = np.array([0.0, 2, 10, 14]), np.array([0, 0, 1, 1])
    >>> davies_bouldin(img, lab), davies_bouldin(img, lab, scatter="mad")  # (1 + 4) / 11, 3 / 11
    (0.45454545454545453, 0.2727272727272727)
    """
    if scatter not in ("variance", "mad"):
        raise ParameterError(f"scatter must be 'variance' or 'mad', got {scatter!r}")
    x, lab = _classes(image, labels)
    k = lab.max() + 1 if lab.size else 0
    cnt = np.bincount(lab, minlength=k)
    keep = np.flatnonzero(cnt > 0)
    if keep.size < 2:
        return float("nan")
    means = np.bincount(lab, weights=x, minlength=k) / np.maximum(cnt, 1)
    dev = (x - means[lab]) ** 2 if scatter == "variance" else np.abs(x - means[lab])
    spread = np.bincount(lab, weights=dev, minlength=k) / np.maximum(cnt, 1)
    c, s = means[keep], spread[keep]
    d = np.abs(c[:, None] - c[None, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (s[:, None] + s[None, :]) / d
    np.fill_diagonal(r, -np.inf)
    return float(np.mean(r.max(axis=1)))
