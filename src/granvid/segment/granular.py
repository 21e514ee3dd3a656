"""A granular foreground segmenter: long-horizon three-point estimation, decided by granules.

The book's RE-SpTmp pipeline combines a temporal segment (three-point estimation, TPE) with
granules of the current frame. Used literally as a background subtractor (TPE over the last three
frames) it finds only the moving edges of objects and fires on sensor noise (F ≈ 0.1–0.6 on CDnet
*highway*). :class:`GranularSegmenter` keeps the two ideas and fixes their reach:

1. **TPE over a long horizon.** The three points of the PERT estimate are tracked online per
   pixel (and colour channel) over the whole stream instead of three frames: ``c`` the
   optimistic (low, ``q_lo``-quantile), ``b`` the most likely (median) and ``a`` the pessimistic
   (high, ``q_hi``-quantile) value, each by stochastic quantile approximation
   (``x ← x + η·(q − [g < x])``). Background ``μ = (a + 4b + c)/6`` and spread
   ``σ = max((a − c)/6, σ_min)`` as in Eq. 2.6–2.7; a pixel *changes* when ``|f − μ| > E·σ``
   (Eq. 2.8, E = 3).
2. **Granules decide as units.** The changed pixels form a set ``X``; the current frame's
   spatio-color granules (Eq. 3.1, Thr = 30, non-overlapping) approximate it. With the inclusion
   degree ``κ(G) = |G ∩ X| / |G|``, the upper approximation is every granule that meets ``X``
   (``κ > 0``) and the decision — the *lower* approximation in the variable-precision sense of
   Ziarko (1993), **[decision]** ``κ ≥ β`` with ``β = 0.5`` — is every granule mostly changed.
   Isolated noise inside a background granule is dropped, objects are filled to their colour
   boundaries.
3. **Selective update.** Only pixels decided background update the three points, so objects
   that pass do not pollute the model; during the first ``warmup`` frames everything updates
   with a larger step so the model settles from the first frame (no look-ahead).
4. **Where the three points start** (:meth:`GranularSegmenter.prime`, **[decision]**). Online,
   they start at the first frame's values, and where an object stood then, the outer points
   stay near its colour long after it has gone: the optimistic point ``c`` rises (and ``a``
   falls) by ``η·q_lo`` = 0.02 grey levels a frame, so a dark car of frame 0 on a bright road
   widens that pixel's band for thousands of frames. Given the first frames of a file
   (``prime``, 60 by default in the CLI, ``--prime``), the three points start at their
   per-pixel median instead — the background wherever objects moved on within it; the
   warm-up then runs as before from the first frame. A live source is not primed.

The last frame's rough approximation is :attr:`GranularSegmenter.approximation`.

References
----------
D. B. Chakraborty, S. K. Pal, *Granular Video Computing*, ch. 2 (TPE, Eq. 2.2–2.9) and ch. 3
(spatio-color granules, Eq. 3.1). W. Ziarko, "Variable precision rough set model", J. Computer
and System Sciences 46 (1993). Stochastic quantile tracking: Robbins–Monro approximation.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from granvid.errors import ParameterError
from granvid.granules import SpatioColor
from granvid.granules._kernels import band_flags, pixels_off
from granvid.types import Approximation, Frame, as_image, to_gray

__all__ = ["GranularSegmenter", "ThreePointModel", "open_close", "prime_frames"]


def _changed(x, a, b, c, E, sigma_min, out) -> None:
    """``out[i]`` = some channel of pixel ``i`` leaves its TPE band ``|x − μ| > E·σ`` (Eq. 2.8,
    :func:`granvid.granules._kernels.off_band`'s test, a channel value at a time:
    :func:`~granvid.granules._kernels.band_flags`)."""
    x = np.ascontiguousarray(x)
    flag = np.empty(x.size, np.bool_)
    band_flags(x, a, b, c, E, sigma_min, flag)
    pixels_off(flag, x.shape[1], out)


@njit(cache=True)
def _update(x, a, b, c, frozen, eta, q_lo, q_hi):  # pragma: no cover - compiled
    """One stochastic-approximation step ``x ← x + η·(q − [v < x])`` of the three tracked
    quantiles (``x``, ``a``, ``b``, ``c`` are ``N × C``); pixels with ``frozen`` set keep their
    values. With three channels the step is taken branch-free over the flat arrays, a frozen
    pixel's with ``η = 0`` (``c ≤ b ≤ a`` always holds, so the ``min`` / ``max`` keep its
    values): the compiler vectorizes that loop, 2.5× faster, the same numbers."""
    half = np.float32(0.5)
    N, C = x.shape
    if C == 3 and x.flags.c_contiguous:
        xf, af, bf, cf = x.reshape(-1), a.reshape(-1), b.reshape(-1), c.reshape(-1)
        for i in range(N):
            e = np.float32(0.0) if frozen[i] else eta
            for k in range(3):  # a constant trip count: unrolled (a range from 3i is not)
                j = 3 * i + k
                v = xf[j]
                ck = cf[j] + e * (q_lo - np.float32(v < cf[j]))
                bk = bf[j] + e * (half - np.float32(v < bf[j]))
                ak = af[j] + e * (q_hi - np.float32(v < af[j]))
                cf[j] = min(ck, bk)
                bf[j] = bk
                af[j] = max(ak, bk)
        return
    for i in range(N):
        if frozen[i]:
            continue
        for k in range(C):
            v = x[i, k]
            ck = c[i, k] + eta * (q_lo - np.float32(v < c[i, k]))
            bk = b[i, k] + eta * (half - np.float32(v < b[i, k]))
            ak = a[i, k] + eta * (q_hi - np.float32(v < a[i, k]))
            c[i, k] = min(ck, bk)
            b[i, k] = bk
            a[i, k] = max(ak, bk)


def open_close(mask: np.ndarray) -> np.ndarray:
    """A foreground mask cleaned as blob trackers do: a 3 × 3 opening (specks), then a 3 × 3
    closing twice (cracks); uint8 0/1."""
    import cv2

    k3 = np.ones((3, 3), np.uint8)
    fg = cv2.morphologyEx(np.asarray(mask, np.uint8), cv2.MORPH_OPEN, k3)
    return cv2.morphologyEx(fg, cv2.MORPH_CLOSE, k3, iterations=2)


def regions(mask: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """The 8-connected regions of a mask: ``(n, labels, stats)`` as OpenCV's
    ``connectedComponentsWithStats`` (label 0 the background, ``stats`` rows x, y, w, h, area).
    The BBDT algorithm is named: it gives the same labels as OpenCV's default choice, which is
    twice as slow with statistics on our masks (0.71 vs 0.33 ms at 320×240)."""
    import cv2

    m = np.asarray(mask)
    m = m.view(np.uint8) if m.dtype == bool else m.astype(np.uint8, copy=False)
    n, lab, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(
        np.ascontiguousarray(m), 8, cv2.CV_32S, cv2.CCL_BBDT
    )
    return n, lab, stats


def prime_frames(images: Sequence[np.ndarray], *, rgb: bool = True) -> np.ndarray:
    """The frames that prime a background model (the first frames of a file, module
    docstring, step 4) stacked ``K × H × W (× C)``; a :class:`ParameterError` for none, for
    frames of different sizes, or (``rgb``) for frames that are not ``H × W × 3``."""
    imgs = [np.asarray(as_image(i)) for i in images]
    if not imgs:
        raise ParameterError("prime needs at least one frame")
    if any(i.shape != imgs[0].shape for i in imgs) or (rgb and (
            imgs[0].ndim != 3 or imgs[0].shape[2] != 3)):  # fmt: skip
        raise ParameterError("prime needs " + ("RGB frames (H×W×3)" if rgb else "frames")
                             + " of one size")  # fmt: skip
    return np.stack(imgs)


class ThreePointModel:
    """The long-horizon three-point (PERT) background model of step 1 above, per pixel and
    channel: ``c``, ``b``, ``a`` = tracked ``q_lo``, median and ``q_hi`` quantiles;
    ``μ = (a + 4b + c)/6``, ``σ = max((a − c)/6, σ_min)`` (Eq. 2.6–2.8 over the whole stream).

    ``changed(x)`` tests ``|x − μ| > E·σ`` on some channel; ``update(x, foreground)`` makes one
    quantile step everywhere but on ``foreground`` (selective update; everything during the first
    ``warmup`` updates, with the larger ``warmup_eta`` step). ``x`` is ``N × C`` (uint8 or
    float32).
    """

    def __init__(
        self,
        *,
        E: float = 3.0,
        q_lo: float = 0.02,
        q_hi: float = 0.98,
        sigma_min: float = 3.0,
        eta: float = 1.0,
        warmup: int = 30,
        warmup_eta: float = 4.0,
    ) -> None:
        if not 0 < q_lo < 0.5 < q_hi < 1:
            raise ParameterError(f"need 0 < q_lo < 0.5 < q_hi < 1, got {q_lo}, {q_hi}")
        if not E > 0 or not eta > 0 or sigma_min < 0 or warmup < 0:
            raise ParameterError("E and eta must be > 0, sigma_min and warmup >= 0")
        self.E, self.q_lo, self.q_hi = float(E), float(q_lo), float(q_hi)
        self.sigma_min, self.eta = float(sigma_min), float(eta)
        self.warmup, self.warmup_eta = int(warmup), float(warmup_eta)
        self.updates = 0
        self._a: np.ndarray | None = None

    def _init(self, x: np.ndarray) -> None:
        if self._a is None:
            self._a = x.astype(np.float32)
            self._b, self._c = self._a.copy(), self._a.copy()
        elif x.shape != self._a.shape:
            raise ParameterError(
                f"frame size changed: {x.shape[0]} pixels × {x.shape[1]} "
                f"channels, model has {self._a.shape[0]} × {self._a.shape[1]}"
            )

    def prime(self, xs: np.ndarray) -> None:
        """Start the three points at the per-pixel (and channel) median of the frames ``xs``
        (``K × N × C``) instead of the first frame's values (module docstring, step 4);
        the warm-up is not skipped. Only before the first :meth:`update`."""
        xs = np.asarray(xs)
        if xs.ndim != 3 or xs.shape[0] < 1:
            raise ParameterError(f"prime needs K × N × C frames, got shape {xs.shape}")
        if self.updates:
            raise ParameterError("prime the model before its first update")
        self._init(np.ascontiguousarray(xs[0]))
        med = np.median(xs, axis=0).astype(np.float32)
        for arr in (self._a, self._b, self._c):
            arr[:] = med

    def changed(self, x: np.ndarray) -> np.ndarray:
        self._init(x)
        out = np.empty(x.shape[0], np.bool_)
        _changed(x, self._a, self._b, self._c, np.float32(self.E), np.float32(self.sigma_min), out)
        return out

    def update(self, x: np.ndarray, foreground: np.ndarray) -> None:
        self._init(x)
        assert self._a is not None
        warm = self.updates < self.warmup
        frozen = (
            np.zeros(x.shape[0], np.bool_)
            if warm
            else np.ascontiguousarray(foreground, np.bool_).ravel()
        )
        if frozen.size != x.shape[0]:
            raise ParameterError(f"foreground has {frozen.size} pixels, frame {x.shape[0]}")
        _update(
            x,
            self._a,
            self._b,
            self._c,
            frozen,
            np.float32(self.warmup_eta if warm else self.eta),
            np.float32(self.q_lo),
            np.float32(self.q_hi),
        )
        self.updates += 1

    def changed_window(self, image: np.ndarray, rows: slice, cols: slice) -> np.ndarray:
        """:meth:`changed` for the window ``image[rows, cols]`` only (``image`` H × W × C, the
        model's frame size); an ``h × w`` bool mask."""
        H, W, C = image.shape
        if self._a is None:
            self._init(np.ascontiguousarray(image).reshape(-1, C))
        win = [np.ascontiguousarray(v.reshape(H, W, C)[rows, cols]) for v in self.bands]
        x = np.ascontiguousarray(image[rows, cols])
        h, w = x.shape[:2]
        out = np.empty(h * w, np.bool_)
        flat = [v.reshape(h * w, C) for v in (x, *win)]
        _changed(*flat, np.float32(self.E), np.float32(self.sigma_min), out)
        return out.reshape(h, w)

    def restart(self, x: np.ndarray, where: np.ndarray) -> None:
        """Start the three points afresh from ``x`` (N × C) at the pixels ``where`` (N bool):
        for places whose background was never seen (an object stood there from the start)."""
        self._init(x)
        w = np.asarray(where, np.bool_).ravel()
        for arr in (self._a, self._b, self._c):
            arr[w] = x[w]

    @property
    def mu(self) -> np.ndarray | None:
        """Background estimate ``μ`` (N × C float32)."""
        if self._a is None:
            return None
        return (self._a + 4 * self._b + self._c) / 6

    @property
    def bands(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The tracked points ``(a, b, c)`` (each N × C float32: the model's own arrays, read
        them, do not write them), or None before the first frame."""
        return None if self._a is None else (self._a, self._b, self._c)


class GranularSegmenter:
    """OpenCV-style background subtractor: ``mask = seg.apply(frame)``; see the module docstring.

    Parameters
    ----------
    **model
        The background model's parameters (:class:`ThreePointModel`: ``E`` the spread multiplier
        of the TPE test, book 3; ``q_lo``, ``q_hi`` the optimistic and pessimistic quantiles;
        ``sigma_min`` the floor on σ; ``eta``, ``warmup``, ``warmup_eta`` the tracking steps).
    thr : float
        Spatio-color granule threshold (Eq. 3.1).
    beta : float
        Inclusion degree from which a granule is decided object.
    connectivity : {4, 8}
        Granule connectivity.
    channels : {"rgb", "gray"}
        **[decision]** ``"rgb"`` (default) tracks the three points per colour channel and a pixel
        changes when any channel leaves its band — gray conversion maps differently coloured
        objects and backgrounds to the same level; ``"gray"`` uses the book's
        ``Y = 0.3R + 0.59G + 0.11B``.
    """

    def __init__(
        self,
        *,
        thr: float = 30.0,
        beta: float = 0.5,
        connectivity: int = 4,
        channels: str = "rgb",
        **model: float,
    ) -> None:
        if channels not in ("rgb", "gray"):
            raise ParameterError(f"channels must be 'rgb' or 'gray', got {channels!r}")
        if not 0 < beta <= 1:
            raise ParameterError(f"beta must be in (0, 1], got {beta}")
        self.channels = channels
        self.model = ThreePointModel(**model)
        self.beta = float(beta)
        self._granulator = SpatioColor(thr, connectivity=connectivity)
        self._shape: tuple[int, int] | None = None
        self.approximation: Approximation | None = None
        self.changed: np.ndarray | None = None

    @property
    def frames_seen(self) -> int:
        return self.model.updates

    @property
    def background(self) -> np.ndarray | None:
        """The current background estimate ``μ`` (H × W × C)."""
        mu = self.model.mu
        return None if mu is None or self._shape is None else mu.reshape(*self._shape, -1)

    def _pixels(self, img: np.ndarray) -> np.ndarray:
        """The model's ``N × C`` values of an RGB frame (its channels, or the book's gray)."""
        if self.channels == "rgb":  # the kernels read the uint8 pixels directly
            return np.ascontiguousarray(img).reshape(-1, 3)
        return np.ascontiguousarray(to_gray(img), dtype=np.float32).reshape(-1, 1)

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """Start the background at the median of ``images`` (the first frames of a file, RGB,
        this segmenter's size; module docstring, step 4), before the first :meth:`apply`;
        True (it primed)."""
        imgs = prime_frames(images)
        if self._shape is not None and imgs.shape[1:3] != self._shape:
            raise ParameterError(f"frame size changed from {self._shape} to {imgs.shape[1:3]}")
        self.model.prime(np.stack([self._pixels(i) for i in imgs]))
        self._shape = imgs.shape[1:3]
        return True

    def apply(self, frame: Frame | np.ndarray) -> np.ndarray:
        img = as_image(frame)
        if img.ndim != 3:
            raise ParameterError("GranularSegmenter needs RGB frames (H×W×3)")
        if self._shape is not None and img.shape[:2] != self._shape:
            raise ParameterError(f"frame size changed from {self._shape} to {img.shape[:2]}")
        self._shape = img.shape[:2]
        g = self._pixels(img)
        self.changed = self.model.changed(g).reshape(self._shape)
        self.granulation = self._granulator(img)
        self.approximation, self.kappa = self.granulation.approximate(self.changed, beta=self.beta)
        self.model.update(g, self.approximation.lower)
        return self.approximation.lower
