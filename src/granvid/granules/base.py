"""The :class:`Granulation` type: granules of one image (or one τ volume).

A granulation stores one granule id per pixel (``labels``). Overlapping granulations (pixels in
several granules) also store the CSR membership ``indptr``/``pixels``: granule ``g`` holds the
flat pixel indices ``pixels[indptr[g]:indptr[g + 1]]``, and ``labels`` then gives each pixel's
*first* granule (the one whose growth reached it first). Reductions of any per-pixel array
(mean, min, max, sum) are compiled kernels over the labels or the CSR rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from granvid.errors import ParameterError
from granvid.granules import _kernels as K
from granvid.types import Approximation

__all__ = ["Granulation", "GranuleStats"]


@dataclass(frozen=True)
class GranuleStats:
    """Per-granule statistics of one per-pixel array (``n × C``; ``C = 1`` for scalars)."""

    count: np.ndarray
    sum: np.ndarray
    min: np.ndarray
    max: np.ndarray

    @property
    def mean(self) -> np.ndarray:
        return self.sum / np.maximum(self.count, 1)[:, None]


@dataclass(eq=False)
class Granulation:
    """Granules of an image of shape ``labels.shape`` (``H × W``, or ``P × H × W`` for
    spatio-temporal granules).

    Attributes
    ----------
    labels : int32 array
        Granule id of every pixel (first granule for overlapping granulations).
    n : int
        Number of granules.
    seeds : int64 array (n,)
        Flat index of each granule's seed (its first pixel for windows/quadtree blocks).
    indptr, pixels : int64 / int32 arrays, optional
        CSR membership of overlapping granules.
    values : float32 array (pixels × C), optional
        The per-pixel values the granules were built from (gives :attr:`mean`).
    method : str
        Name of the granulation; ``params`` its parameters.
    """

    labels: np.ndarray
    n: int
    seeds: np.ndarray
    indptr: np.ndarray | None = None
    pixels: np.ndarray | None = None
    values: np.ndarray | None = None
    method: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    _bbox: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return self.labels.shape

    @property
    def overlapping(self) -> bool:
        return self.indptr is not None

    @cached_property
    def size(self) -> np.ndarray:
        """Pixels per granule (members, counting shared pixels in each granule)."""
        if self.indptr is not None:
            return np.diff(self.indptr)
        return np.bincount(self.labels.ravel(), minlength=self.n)

    def boxes(self) -> np.ndarray:
        """``n × 4`` float ``x, y, w, h`` of each granule (the box convention of
        :class:`~granvid.types.Box`)."""
        b = self.bbox.astype(np.float64)
        b[:, 2:] -= b[:, :2]
        return b

    @property
    def bbox(self) -> np.ndarray:
        """``n × 4`` int32 ``x0, y0, x1, y1`` (exclusive) of each granule: the spatial extent
        the kernels work on; :meth:`boxes` gives the public ``x, y, w, h``."""
        if self._bbox is None:
            H, W = self.shape[-2:]
            if self.indptr is not None:
                assert self.pixels is not None
                self._bbox = K.bbox_csr(self.indptr, self.pixels, W)
            else:
                self._bbox = K.bbox_labels(self.labels.ravel(), H, W, self.n)
        return self._bbox

    @property
    def seed_coords(self) -> np.ndarray:
        """Seeds as ``n × ndim`` coordinates (``y, x`` or ``p, y, x``)."""
        return np.stack(np.unravel_index(self.seeds, self.shape), axis=1)

    @cached_property
    def mean(self) -> np.ndarray:
        """Mean of :attr:`values` per granule (``n × C``)."""
        if self.values is None:
            raise ParameterError("this granulation was built without pixel values")
        return self.stats(self.values).mean

    def _flat(self, values: np.ndarray) -> np.ndarray:
        v = np.asarray(values)
        npix = int(np.prod(self.shape))
        if v.shape[: len(self.shape)] == self.shape:
            v = v.reshape(npix, -1)
        elif v.ndim == 1 or (v.ndim == 2 and v.shape[0] == npix):
            v = v.reshape(npix, -1)
        else:
            raise ParameterError(
                f"values of shape {v.shape} do not match the granulation's {self.shape}"
            )
        return np.ascontiguousarray(v, dtype=np.float32)

    def stats(self, values: np.ndarray) -> GranuleStats:
        """Count, sum, min and max of ``values`` (shape ``labels.shape`` or ``(*shape, C)``)
        per granule, over each granule's member pixels."""
        v = self._flat(values)
        if self.indptr is not None:
            assert self.pixels is not None
            cnt, s, lo, hi = K.stats_csr(self.indptr, self.pixels, v)
        else:
            cnt, s, lo, hi = K.stats_labels(self.labels.ravel(), v, self.n)
        return GranuleStats(cnt, s, lo, hi)

    def means(self, *images: np.ndarray) -> list[np.ndarray]:
        """Per-granule means (``n × C`` float64, as :meth:`stats`) of several images of the
        granulation's size in one pass (crisp granulations; overlapping ones go through
        :meth:`stats`)."""
        if self.indptr is not None or not images:
            return [self.stats(im).mean for im in images]
        vals = np.stack([np.asarray(im).reshape(self.labels.size, -1) for im in images])
        if vals.shape[1] != self.labels.size:
            raise ParameterError(f"images do not match the granulation's {self.shape}")
        return list(K.mean_labels(self.labels.ravel(), vals, self.n))

    def reduce(self, values: np.ndarray, op: str = "mean") -> np.ndarray:
        """Per-granule ``mean``/``min``/``max``/``sum`` of a per-pixel array (``n`` or
        ``n × C``)."""
        if op not in ("mean", "min", "max", "sum"):
            raise ParameterError(f"op must be mean, min, max or sum, got {op!r}")
        st = self.stats(values)
        out = st.mean if op == "mean" else getattr(st, op)
        scalar = np.asarray(values).shape == self.shape
        return out[:, 0] if scalar else out

    def minmax(
        self, gray: np.ndarray, rows: slice = slice(None), cols: slice = slice(None)
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per-granule min and max of a scalar image (crisp granulations; the hot path of the
        rough-entropy threshold). With a window ``[rows, cols]`` (label-image granulations
        only) only its pixels are read: exact for the granules inside it, ``inf``/``-inf`` for
        those outside, partial for those crossing its edge."""
        if self.indptr is not None:
            st = self.stats(gray)
            return st.min[:, 0], st.max[:, 0]
        if np.shape(gray) != self.labels.shape:
            raise ParameterError(
                f"image of shape {np.shape(gray)} for a granulation of {self.shape}"
            )
        g = np.ascontiguousarray(gray[rows, cols], dtype=np.float32).ravel()
        return K.minmax_labels(np.ascontiguousarray(self.labels[rows, cols]).ravel(), g, self.n)

    def approximate(self, x: np.ndarray, *, beta: float = 1.0) -> tuple[Approximation, np.ndarray]:
        """Rough approximation of a pixel set ``x`` (boolean, image shape) by these granules.

        With the inclusion degree ``κ(G) = |G ∩ X| / |G|``: ``lower`` = union of granules with
        ``κ ≥ beta`` (``beta = 1``: Pawlak's lower approximation, granules inside ``X``; ``beta <
        1``: Ziarko's variable-precision lower approximation), ``upper`` = union of granules with
        ``κ > 0``. Returns the approximation and ``κ`` per granule.
        """
        if not 0 < beta <= 1:
            raise ParameterError(f"beta must be in (0, 1], got {beta}")
        xm = np.asarray(x, bool)
        if xm.shape != self.shape:
            raise ParameterError(f"set mask {xm.shape} does not match granulation {self.shape}")
        if self.indptr is None:
            lo = np.empty(xm.size, np.bool_)
            up = np.empty(xm.size, np.bool_)
            kappa = K.inclusion_masks(self.labels.ravel(), xm.ravel(), self.n, beta, lo, up)
            return Approximation(lo.reshape(self.shape), up.reshape(self.shape)), kappa
        kappa = self.stats(xm.astype(np.float32)).mean[:, 0]
        assert self.pixels is not None
        owner = np.repeat(np.arange(self.n), self.size)
        lo = np.zeros(xm.size, bool)
        up = np.zeros(xm.size, bool)
        lo[self.pixels[(kappa >= beta)[owner]]] = True
        up[self.pixels[(kappa > 0)[owner]]] = True
        return Approximation(lo.reshape(self.shape), up.reshape(self.shape)), kappa

    def csr(self) -> tuple[np.ndarray, np.ndarray]:
        """``(indptr, pixels)`` membership (derived from ``labels`` for crisp granulations)."""
        if self.indptr is not None:
            assert self.pixels is not None
            return self.indptr, self.pixels
        flat = self.labels.ravel()
        order = np.argsort(flat, kind="stable").astype(np.int32)
        indptr = np.concatenate([[0], np.cumsum(np.bincount(flat, minlength=self.n))])
        return indptr.astype(np.int64), order

    def granule_mask(self, g: int) -> np.ndarray:
        """Boolean mask of granule ``g``'s pixels."""
        if not 0 <= g < self.n:
            raise ParameterError(f"granule {g} out of range 0..{self.n - 1}")
        if self.indptr is None:
            return self.labels == g
        assert self.pixels is not None
        m = np.zeros(int(np.prod(self.shape)), bool)
        m[self.pixels[self.indptr[g] : self.indptr[g + 1]]] = True
        return m.reshape(self.shape)

    def membership_count(self) -> np.ndarray:
        """Number of granules containing each pixel (1 everywhere for crisp granulations)."""
        if self.indptr is None:
            return np.ones(self.shape, np.int32)
        assert self.pixels is not None
        return np.bincount(self.pixels, minlength=int(np.prod(self.shape))).reshape(self.shape)

    def boundaries(self) -> np.ndarray:
        """Pixels where the (first-granule) label differs from the right or lower neighbour."""
        lab = self.labels if self.labels.ndim == 2 else self.labels[0]
        b = np.zeros(lab.shape, bool)
        b[:, :-1] |= lab[:, :-1] != lab[:, 1:]
        b[:-1, :] |= lab[:-1, :] != lab[1:, :]
        return b
