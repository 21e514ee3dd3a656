"""Granulations of images and videos (SPEC §1.4); hot loops compiled in ``_kernels``.

Exports are imported on first use (:mod:`granvid._lazy`), so importing a light submodule
(``granvid.granules.draw``'s names) does not load the compiled kernels."""

from granvid._lazy import lazy_exports

__all__ = [
    "Granulation",
    "GranuleStats",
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
__getattr__, __dir__ = lazy_exports(
    __name__, {n: "base" if n in ("Granulation", "GranuleStats") else "methods" for n in __all__}
)
