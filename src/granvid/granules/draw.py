"""Pictures of granulations: granule boundaries over the image (book Fig. 3.2)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the CLI reads METHODS at start-up: no kernels, no OpenCV until drawing
    from granvid.granules.base import Granulation

__all__ = ["draw_granules", "panel", "granulators", "GranulePanels", "METHODS"]

#: the granulations ``granvid granulate`` draws
METHODS = ("windows", "quadtree", "spatio-color", "spatio-temporal")


def draw_granules(
    image: np.ndarray,
    g: Granulation,
    *,
    color=(255, 40, 40),
    overlap_color=(0, 220, 255),
    moving: np.ndarray | None = None,
) -> np.ndarray:
    """RGB picture of ``image`` with the granule boundaries drawn.

    Overlapping granulations tint pixels that belong to several granules; for spatio-temporal
    granulations the boundaries of the first τ layer are drawn and ``moving`` (a per-granule
    boolean) tints the moving granules.
    """
    img = np.asarray(image)
    out = (np.repeat(img[..., None], 3, 2) if img.ndim == 2 else img[..., :3]).astype(np.uint8)
    out = out.copy()
    if g.overlapping:
        multi = g.membership_count() > 1
        out[multi] = (0.5 * out[multi] + 0.5 * np.array(overlap_color)).astype(np.uint8)
    if moving is not None:
        lab = g.labels[0] if g.labels.ndim == 3 else g.labels
        m = moving[lab]
        out[m] = (0.4 * out[m] + 0.6 * np.array((40, 255, 40))).astype(np.uint8)
    out[g.boundaries()] = color
    return out


def panel(images: list[np.ndarray], titles: list[str]) -> np.ndarray:
    """Images side by side with a title strip above each."""
    import cv2

    h = max(im.shape[0] for im in images)
    cols = []
    for im, t in zip(images, titles):
        strip = np.full((18, im.shape[1], 3), 255, np.uint8)
        cv2.putText(strip, t, (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
        body = np.zeros((h, im.shape[1], 3), np.uint8)
        body[: im.shape[0]] = im
        cols.append(np.vstack([strip, body]))
        cols.append(np.full((h + 18, 4, 3), 255, np.uint8))
    return np.hstack(cols[:-1])


def granulators(
    method: str,
    thrs: list[float | None],
    *,
    connectivity: int = 4,
    overlap: bool = False,
    P: int = 6,
) -> list:
    """One granulator per threshold (``None``: the method's own rule) for ``method`` of
    :data:`METHODS`: a callable image → :class:`Granulation`, or for spatio-temporal granules
    a :class:`SpatioTemporal` (``update(image)``)."""
    from granvid.granules.methods import Quadtree, SpatioColor, SpatioTemporal, windows
    from granvid.types import to_gray

    makers = []
    for t in thrs:
        if method == "windows":
            makers.append(lambda im, t=int(t): windows(im.shape[:2], t, image=im))
        elif method == "quadtree":
            q = Quadtree(threshold=t)
            makers.append(lambda im, q=q: q(to_gray(im)))
        elif method == "spatio-color":
            makers.append(SpatioColor(t, connectivity=connectivity, overlap=overlap))
        else:
            makers.append(SpatioTemporal(P, thr_t=t, connectivity=connectivity))
    return makers


class GranulePanels:
    """A run-loop stage (:func:`granvid.run.run`): each threshold's granules of the frame,
    drawn; the result is the strip (input + one panel per threshold, book Fig. 3.2), the
    first panel and one row per threshold (frame, thr, granules, ms), or ``None`` for a frame
    before ``start`` (spatio-temporal granules only remember it). ``options``: those of
    :func:`granulators`."""

    def __init__(
        self, method: str, thrs: list[float | None], *, start: int = 0, **options: object
    ) -> None:
        self.method, self.thrs, self.start = method, thrs, start
        self.makers = granulators(method, thrs, **options)

    def __call__(self, f):  # noqa: ANN001, ANN204 - a Frame -> (strip, panel, rows) | None
        import time

        pics, titles, rows = [], [], []
        for t, make in zip(self.thrs, self.makers):
            t1 = time.perf_counter()
            if self.method == "spatio-temporal":
                g = make.update(f.image)
                if g is None:
                    continue
                shown = g.params["thr_t"]
                pic = draw_granules(f.image, g, moving=g.mean[:, 0] >= shown)
            else:
                g = make(f.image)
                pic = draw_granules(f.image, g)
                shown = g.params.get("threshold", t)  # quadtree's GrTh may come from its rule
            ms = 1000 * (time.perf_counter() - t1)
            rows.append({"frame": f.index, "thr": shown, "granules": g.n, "ms": ms})
            pics.append(pic)
            titles.append(f"{self.method} {shown:.4g}: {g.n} granules")
        if not pics or f.index < self.start:
            return None
        return panel([f.image] + pics, ["input"] + titles), pics[0], rows
