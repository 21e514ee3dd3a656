"""Temporal segmentation (book §2.2): three-point estimation (TPE), linear-dependence change
detection (LDD) and OpenCV's MOG2/KNN behind the same ``apply(frame) -> mask`` protocol."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import cv2
import numpy as np

from granvid.errors import ParameterError
from granvid.types import Frame, as_image, to_gray

__all__ = ["TPESegmenter", "LDDSegmenter", "OpenCVSubtractor"]


class TPESegmenter:
    """Three-point-estimation background model (book Eq. 2.2–2.9, SPEC §2.2).

    From the previous ``n`` gray frames (``n ≥ 3``): per pixel ``a = max``, ``b = median``,
    ``c = min``; background ``μ = (a + 4b + c)/6``, spread ``σ = (a − c)/6``; a pixel is
    foreground when ``|f_t − μ| > E·σ``.

    Parameters
    ----------
    n : int
        Previous frames used (book: 3).
    E : float
        Spread multiplier (book: 3).
    sigma_min : float
        **[decision]** floor on σ, in gray levels (default 2), so a perfectly static pixel does not
        fire on sensor noise; ``0`` gives the book's rule exactly.

    Until ``n`` frames have been seen :meth:`apply` returns an empty mask.
    """

    def __init__(self, n: int = 3, *, E: float = 3.0, sigma_min: float = 2.0) -> None:
        if n < 3:
            raise ParameterError(f"TPE needs n >= 3 previous frames, got {n}")
        if not E > 0:
            raise ParameterError(f"E must be > 0, got {E}")
        if sigma_min < 0:
            raise ParameterError(f"sigma_min must be >= 0, got {sigma_min}")
        self.n, self.E, self.sigma_min = n, float(E), float(sigma_min)
        self._hist: deque[np.ndarray] = deque(maxlen=n)
        self.mu: np.ndarray | None = None
        self.sigma: np.ndarray | None = None

    def model(
        self, rows: slice = slice(None), cols: slice = slice(None)
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(μ, σ)`` of the frames held (σ floored), in the window ``[rows, cols]``."""
        stack = np.stack([h[rows, cols] for h in self._hist])
        a, c = stack.max(axis=0), stack.min(axis=0)
        b = (
            np.median(stack, axis=0) if len(self._hist) > 3 else (stack.sum(axis=0) - a - c)
        )  # median of three = sum − max − min
        mu = (a + 4.0 * b + c) / 6.0
        sigma = np.maximum((a - c) / 6.0, self.sigma_min)
        return mu, sigma

    def apply(self, frame: Frame | np.ndarray) -> np.ndarray:
        g = self._push(frame)
        if g is None:
            return np.zeros(self._hist[-1].shape, bool)
        self.mu, self.sigma = self.model()
        mask = np.abs(g - self.mu) > self.E * self.sigma
        self._hist.append(g)
        return mask

    def apply_window(self, frame: Frame | np.ndarray, rows: slice, cols: slice) -> np.ndarray:
        """:meth:`apply` tested in the window ``[rows, cols]`` only (the whole frame still enters
        the history); an ``h × w`` mask. ``mu`` and ``sigma`` are left as they were."""
        g = self._push(frame)
        if g is None:
            return np.zeros(self._hist[-1][rows, cols].shape, bool)
        mu, sigma = self.model(rows, cols)
        mask = np.abs(g[rows, cols] - mu) > self.E * sigma
        self._hist.append(g)
        return mask

    def _push(self, frame: Frame | np.ndarray) -> np.ndarray | None:
        """Gray of ``frame``; None (and the frame stored) while fewer than ``n`` are held."""
        img = as_image(frame)
        g = to_gray(img)
        if np.may_share_memory(g, img):  # a float gray frame is kept as given: copy it
            g = g.copy()
        if self._hist and self._hist[-1].shape != g.shape:
            raise ParameterError(f"frame size changed from {self._hist[-1].shape} to {g.shape}")
        if len(self._hist) < self.n:
            self._hist.append(g)
            return None
        return g


class LDDSegmenter:
    """Linear-dependence change detection (Durucan & Ebrahimi 2001), the book's LDD baseline.

    Each pixel is compared with the reference frame over a ``w × w`` window through the Wronskian
    of the two intensity vectors, ``W(x, y) = mean((x_i/y_i)²) − mean(x_i/y_i)``, ``x`` the current
    and ``y`` the reference window (gray levels + 1 so no ratio divides by zero); ``W = 0`` when
    the vectors are equal. **[decision]** The test is made symmetric, ``max(W(x, y), W(y, x)) >
    threshold``, so brightening and darkening both count. Book settings (§2.6.2): 5 × 5 window,
    threshold 0.05, reference = the frame before the previous (``lag=2``).
    """

    def __init__(self, window: int = 5, threshold: float = 0.05, *, lag: int = 2) -> None:
        if window < 1 or window % 2 == 0:
            raise ParameterError(f"window must be an odd number >= 1, got {window}")
        if lag < 1:
            raise ParameterError(f"lag must be >= 1, got {lag}")
        self.window, self.threshold, self.lag = window, float(threshold), lag
        self._hist: deque[np.ndarray] = deque(maxlen=lag)

    def _w(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        r = x / y
        k = (self.window, self.window)
        m1 = cv2.boxFilter(r, -1, k, borderType=cv2.BORDER_REFLECT)
        m2 = cv2.boxFilter(r * r, -1, k, borderType=cv2.BORDER_REFLECT)
        return m2 - m1

    def apply(self, frame: Frame | np.ndarray) -> np.ndarray:
        g = to_gray(as_image(frame)) + 1.0
        if len(self._hist) < self.lag:
            self._hist.append(g)
            return np.zeros(g.shape, bool)
        ref = self._hist[0]
        self._hist.append(g)
        return np.maximum(self._w(g, ref), self._w(ref, g)) > self.threshold


class OpenCVSubtractor:
    """OpenCV's MOG2 (Zivkovic 2004/2006) or KNN (Zivkovic & van der Heijden 2006) background
    subtractor with shadow detection off by default (shadows count as background under CDnet
    rules)."""

    def __init__(
        self, method: str = "mog2", *, shadows: bool = False, history: int = 500, **kwargs: float
    ) -> None:
        if method == "mog2":
            self._bs = cv2.createBackgroundSubtractorMOG2(
                history=history, detectShadows=shadows, **kwargs
            )
        elif method == "knn":
            self._bs = cv2.createBackgroundSubtractorKNN(
                history=history, detectShadows=shadows, **kwargs
            )
        else:
            raise ParameterError(f"method must be 'mog2' or 'knn', got {method!r}")
        self.method = method

    def apply(self, frame: Frame | np.ndarray) -> np.ndarray:
        return self._bs.apply(as_image(frame)) == 255

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """Start the model from the per-pixel median of ``images`` (the first frames of a file;
        ``learningRate=1`` makes that image the whole model), as
        :meth:`~granvid.segment.granular.GranularSegmenter.prime` starts its three points:
        the same start for every background model (:func:`granvid.run.prime`)."""
        from granvid.segment.granular import prime_frames

        imgs = prime_frames(images, rgb=False)
        self._bs.apply(np.median(imgs, axis=0).astype(np.uint8), learningRate=1.0)
        return True
