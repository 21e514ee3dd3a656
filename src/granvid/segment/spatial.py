"""Spatial segmentation (book §2.3): rough-entropy thresholding over granules, and Otsu.

* :func:`threshold_rough_entropy` — ``T* = argmax_T RE_T`` over any granulation (SPEC §1.3),
  from per-granule (min, max, size) in O(#granules + L);
* :class:`RESegmenter` — a stream segmenter: **RE-UnEqGr** (quadtree granules decomposed once on
  the first frame and reused, T* searched within ±``search`` gray levels of the previous frame's,
  SPEC §2.1) or RE over equal windows (4 × 4, 6 × 6; Pal et al. 2005);
* :class:`OtsuSegmenter` — Otsu's threshold (scikit-image) as the classical baseline.

The rough-fuzzy entropy (RFE) of Sen & Pal (2009) is not shipped: its exact crisp-set,
crisp-granule form could not be established from the sources available here, and the issue asks
not to invent one.
"""

from __future__ import annotations

import numpy as np

from granvid.errors import ParameterError
from granvid.granules import Granulation, Quadtree, windows
from granvid.rough.entropy import RoughEntropyCurve, optimal_threshold
from granvid.types import Frame, as_image, to_gray

__all__ = ["threshold_rough_entropy", "RESegmenter", "OtsuSegmenter"]


def _gray_u8(image: np.ndarray) -> np.ndarray:
    g = to_gray(image) if np.asarray(image).ndim == 3 else np.asarray(image, np.float32)
    return np.clip(np.rint(g), 0, 255).astype(np.float32)


def threshold_rough_entropy(
    image: np.ndarray,
    granulation: Granulation | str = "quadtree",
    *,
    base: float = 10.0,
    noise_rule: bool = True,
    window: tuple[int, int] | None = None,
    size: int = 4,
) -> tuple[int, RoughEntropyCurve]:
    """Rough-entropy threshold of a gray (or RGB) image over granules.

    Parameters
    ----------
    granulation : Granulation, "quadtree" or "windows"
        The granules (a given granulation is reused as is, e.g. the first frame's quadtree).
    base : float
        Logarithm base of the rough entropy (book: 10; also e, 2).
    noise_rule : bool
        Exclude thresholds whose object or background roughness is ≤ 1/base (SPEC §1.3).
    window : (lo, hi), optional
        Search only there.
    size : int
        Window side for ``"windows"``.

    Returns
    -------
    T*, and the full :class:`~granvid.rough.entropy.RoughEntropyCurve` (RE, RO, RB per T).
    """
    g = _gray_u8(image)
    if isinstance(granulation, str):
        if granulation == "quadtree":
            granulation = Quadtree()(g)
        elif granulation == "windows":
            granulation = windows(g.shape, size)
        else:
            raise ParameterError(
                f"granulation must be 'quadtree', 'windows' or a Granulation, got {granulation!r}"
            )
    if granulation.shape != g.shape:
        raise ParameterError(f"granulation {granulation.shape} does not match image {g.shape}")
    lo, hi = granulation.minmax(g)
    curve = optimal_threshold(
        lo.astype(np.int64),
        hi.astype(np.int64),
        granulation.size,
        base=base,
        noise_rule=noise_rule,
        window=window,
    )
    return curve.threshold, curve


class RESegmenter:
    """Rough-entropy segmentation of a stream (RE-UnEqGr by default).

    Parameters
    ----------
    granules : {"quadtree", "windows"}
        Quadtree (RE-UnEqGr, decomposed on the first frame and reused) or equal windows.
    size : int
        Window side for ``"windows"`` (book: 4 or 6).
    search : int or None
        After the first frame search T* within ±``search`` of the previous T* (**[decision]**
        16, SPEC §2.1); ``None`` searches all levels every frame.
    polarity : {"bright", "dark"}
        Which side of T* is object (``> T*`` or ``≤ T*``).
    """

    def __init__(
        self,
        granules: str = "quadtree",
        *,
        size: int = 4,
        search: int | None = 16,
        base: float = 10.0,
        noise_rule: bool = True,
        polarity: str = "bright",
    ) -> None:
        if granules not in ("quadtree", "windows"):
            raise ParameterError(f"granules must be 'quadtree' or 'windows', got {granules!r}")
        if polarity not in ("bright", "dark"):
            raise ParameterError(f"polarity must be 'bright' or 'dark', got {polarity!r}")
        if search is not None and search < 0:
            raise ParameterError(f"search must be >= 0, got {search}")
        self.granules, self.size, self.search = granules, size, search
        self.base, self.noise_rule, self.polarity = base, noise_rule, polarity
        self.granulation: Granulation | None = None
        self.threshold: int | None = None
        self.curve: RoughEntropyCurve | None = None

    def apply(self, frame: Frame | np.ndarray) -> np.ndarray:
        g = _gray_u8(as_image(frame))
        if self.granulation is None:
            self.granulation = (
                Quadtree()(g) if self.granules == "quadtree" else windows(g.shape, self.size)
            )
        elif self.granulation.shape != g.shape:
            raise ParameterError(f"frame size changed from {self.granulation.shape} to {g.shape}")
        window = None
        if self.threshold is not None and self.search is not None:
            window = (self.threshold - self.search, self.threshold + self.search)
        self.threshold, self.curve = threshold_rough_entropy(
            g, self.granulation, base=self.base, noise_rule=self.noise_rule, window=window
        )
        mask = g > self.threshold
        return mask if self.polarity == "bright" else ~mask


class OtsuSegmenter:
    """Otsu's threshold per frame (scikit-image), object side ``> T`` (or ``≤ T``)."""

    def __init__(self, *, polarity: str = "bright") -> None:
        if polarity not in ("bright", "dark"):
            raise ParameterError(f"polarity must be 'bright' or 'dark', got {polarity!r}")
        self.polarity = polarity
        self.threshold: float | None = None

    def apply(self, frame: Frame | np.ndarray) -> np.ndarray:
        from skimage.filters import threshold_otsu

        g = _gray_u8(as_image(frame))
        self.threshold = float(threshold_otsu(g)) if g.min() < g.max() else float(g.min())
        mask = g > self.threshold
        return mask if self.polarity == "bright" else ~mask
