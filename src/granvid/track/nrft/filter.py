"""Steps 1–3: the granules' temporal inputs, the NRS filter (Eq. 4.1–4.7) and Algorithm 2.

:class:`NRSFilter` turns each frame into the object map NRFT splits into objects: spatio-color
granules (Eq. 3.1), ``δ_c`` and ``δ_P`` (Eq. 4.1–4.2, with the long-horizon three-point
background as a **[decision]**), the ``P`` lower/upper maps ``low(O_c)``, ``upp(O_c)``
(Eq. 4.3–4.6, the upper maps variable-precision), the filter SNR (Eq. 4.7) and Algorithm 2's
adaptation of ``T1``, ``T2`` and ``P``. The package docstring (:mod:`granvid.track.nrft`)
states every reading.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from granvid.granules import SpatioColor
from granvid.granules import _kernels as K
from granvid.segment.granular import ThreePointModel
from granvid.track.nrft.config import NRFTConfig

__all__ = ["NRSFilter"]


def _apart(a: np.ndarray, b: np.ndarray, thr: float) -> np.ndarray:
    """Rows of the ``n × C`` granule means ``a`` and ``b`` whose L∞ distance exceeds ``thr``
    (Eq. 4.1–4.2's ``δ``): a channel at a time, which is five times faster than numpy's
    ``max(axis=1)`` over three columns."""
    far = np.abs(a - b) > thr
    out = far[:, 0].copy()
    for c in range(1, far.shape[1]):
        out |= far[:, c]
    return out


class NRSFilter:
    """The neighborhood rough filter of one stream: ``low, upp, info = filter(img, history,
    index)``; :attr:`maps` gives the last frame's ``P`` maps, :attr:`gran` its granules and
    :attr:`bg` the three-point background (updated by the tracker, outside the objects).
    ``every_share``: the caller takes every granule's band share of each frame
    (:meth:`off_background`), so the first request computes all of them in one vectorized pass
    instead of the ones asked for per pixel and the rest again."""

    def __init__(self, config: NRFTConfig, *, every_share: bool = False) -> None:
        self.config = c = config
        self.every_share = every_share
        self.granulator = SpatioColor(c.thr, overlap=c.overlap)
        self.bg = ThreePointModel()
        self.T1, self.T2, self.P = c.T1, c.T2, c.P
        self.gran = None
        self._fm: tuple | None = None
        self._share: np.ndarray | None = None
        self._fm_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def __call__(
        self, img: np.ndarray, history: Sequence[np.ndarray], frame_index: int
    ) -> tuple[np.ndarray, np.ndarray, dict]:
        """Steps 1–3 on ``img`` (the last of ``history``, the frames kept, oldest first):
        the granules' temporal inputs, the NRS filter's object map — lower and upper masks —
        and the frame's log entry; Algorithm 2 then adapts ``T1``, ``T2``, ``P``."""
        H, W = img.shape[:2]
        gran = self.granulator(img)
        P = min(self.P, len(history) - 1)
        frames = list(history)[::-1][: P + 1]  # f_t, f_{t-1}, …
        bands = self.bg.bands if self.config.background else None
        if bands is not None and P >= 1 and gran.indptr is None and img.shape[2] == 3:
            # the hot path: f_t, f_{t−1} and the background in one compiled pass
            flat = [np.ascontiguousarray(f).reshape(H * W, 3) for f in frames[:2]]
            ints = all(f.dtype == np.uint8 for f in flat)
            m0, m1, bmean = K.mean_labels_tpe(gran.labels.ravel(), gran.n, *flat, *bands, ints)
            means = [m0, m1]
        else:
            means = gran.means(*frames[: min(self.config.object_maps + 1, P + 1)])
            bmean = None if bands is None else gran.means(self.bg.mu.reshape(H, W, -1))[0]
        if self.config.past != "background" and len(means) < P + 1:
            means.extend(gran.means(*frames[len(means) : P + 1]))
        cur = means[0]
        dP = np.zeros(gran.n, bool)
        if self.config.past != "background":
            for p in range(1, P + 1):
                dP |= _apart(cur, means[p], self.T2)
        if bmean is not None:
            dP |= _apart(cur, bmean, self.T2)
        low = np.zeros((H, W), bool)
        upp = np.zeros((H, W), bool)
        # the P filter outputs; those beyond the object map are computed when asked for
        self._fm = (gran, frames, means, dP, self.T1, P)
        # background shares of granules (variable-precision upper maps), filled as needed
        self._share = np.full(gran.n, np.nan) if bands is not None else None
        self._fm_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for c in range(1, min(self.config.object_maps, P) + 1):
            lo_c, up_c = self.map(c)
            low |= lo_c
            upp |= up_c
        low, upp = low.ravel(), upp.ravel()
        nl, nu = np.count_nonzero(low), np.count_nonzero(upp)
        noise = nu - nl
        snr = 20 * math.log10(nl / noise) if nl and noise else (math.inf if nl else -math.inf)
        info = {
            "frame": frame_index,
            "granules": gran.n,
            "P": P,
            "T1": self.T1,
            "T2": self.T2,
            "low": nl,
            "upp": nu,
            "snr": snr,
        }
        # Algorithm 2: adapt for the next frame. **[decision]** the book gives no bounds; here
        # T1 ∈ [T1₀/2, T1₀], T2 ∈ [T2₀, 2·T2₀], P ∈ [P₀, P_max], and each drifts back to its
        # initial value when its condition no longer holds (else T2 runs away on scenes whose
        # objects are mostly "boundary" by nature: uniform bodies changing only at their edges)
        c = self.config
        share = noise / nu if nu else 0.0
        if nu and nl < c.min_low:
            self.T1 = max(c.T1 / 2, self.T1 * 0.8)
        else:
            self.T1 = min(c.T1, self.T1 / 0.8)
        if nu and share > c.max_noise:
            self.T2 = min(2 * c.T2, self.T2 * 1.25)
        else:
            self.T2 = max(c.T2, self.T2 / 1.25)
        if nu and nl >= c.min_low and share <= c.max_noise and snr < c.snr_min:
            self.P = min(c.P_max, self.P + 2)
        elif snr > c.snr_min + 6 and self.P > c.P:
            self.P -= 1
        info["noise_share"] = share
        self.gran = gran
        return low.reshape(H, W), upp.reshape(H, W), info

    def map(self, c: int) -> tuple[np.ndarray, np.ndarray]:
        """``(low(O_c), upp(O_c))`` of the last frame (Eq. 4.3–4.6)."""
        if c in self._fm_cache:
            return self._fm_cache[c]
        gran, frames, means, dP, T1, _ = self._fm
        while len(means) <= c:
            means.extend(gran.means(frames[len(means)]))
        H, W = gran.shape
        dc = _apart(means[c - 1], means[c], T1)
        Ic = np.empty((H, W), np.bool_)
        Uc = np.empty((H, W), np.uint8)
        up_c = np.zeros((H, W), np.bool_)
        low_in, upp_in = dP & dc, dP | dc
        if self._share is not None and self.config.upper_share > 0:
            # variable precision: outside I_c, U_c keeps the granules mostly off the background
            loose = upp_in & ~low_in
            upp_in &= low_in | (self._shares(loose) >= self.config.upper_share)
        if K.lower_upper_inputs(gran.labels.ravel(), low_in, upp_in, Ic.ravel(), Uc.ravel()):
            n, lab = cv2.connectedComponents(Uc, connectivity=8)
            K.regions_meeting(lab.ravel(), Ic.ravel(), n, up_c.ravel())
        self._fm_cache[c] = (Ic, up_c)
        return self._fm_cache[c]

    def _shares(self, which: np.ndarray) -> np.ndarray:
        """Each granule's share of pixels off the background (the three-point band test,
        Eq. 2.8), computed for the granules of ``which`` not yet known; NaN for the others."""
        need = which & np.isnan(self._share)
        if need.any() and self.every_share:  # all of them now (class docstring)
            need = np.isnan(self._share)
        if need.any():
            gran, frames = self._fm[0], self._fm[1]
            img = np.ascontiguousarray(frames[0]).reshape(-1, 3)
            bg = self.bg
            if gran.indptr is None and 2 * np.count_nonzero(need) > need.size:
                # most granules: every value's test in one vectorized pass, then the counts
                flag = np.empty(img.size, np.bool_)
                K.band_flags(img, *bg.bands, bg.E, bg.sigma_min, flag)
                got = K.granule_off_share(gran.labels.ravel(), gran.n, flag, img.shape[1])
            elif gran.indptr is None:
                got = K.band_share(gran.labels.ravel(), need, img, *bg.bands, bg.E, bg.sigma_min)
            else:  # overlapping granules: each granule's own pixels
                off = bg.changed(img).reshape(gran.shape + (1,)).astype(np.float32)
                got = gran.means(off)[0][:, 0]
            self._share[need] = got[need]
        return self._share

    def off_background(self) -> np.ndarray | None:
        """Every granule's share of pixels off the three-point background (Eq. 2.8) on the last
        frame — the inclusion degree ``κ`` of the granular segmenter's decision (its
        variable-precision lower approximation is ``κ ≥ β``) — or ``None`` when the filter
        keeps no background or the granules overlap."""
        if self._share is None or self._fm is None or self._fm[0].indptr is not None:
            return None
        return self._shares(np.ones(self._share.size, np.bool_))

    @property
    def maps(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The ``P`` outputs ``(low(O_c), upp(O_c))``, ``c = 1..P``, of the last frame
        (Eq. 4.3–4.6)."""
        if self._fm is None:
            return []
        return [self.map(c) for c in range(1, self._fm[5] + 1)]
