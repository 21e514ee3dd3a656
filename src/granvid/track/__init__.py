"""Trackers: RE-SpTmp (ch. 2, partially supervised), NRFT (ch. 4, unsupervised).

Exports are imported on first use (:mod:`granvid._lazy`): ``granvid.track.registry`` names
every method without loading any of them."""

from granvid._lazy import lazy_exports

__all__ = ["RESpTmpTracker", "RESpTmpConfig", "SelfCorrecting"]
__getattr__, __dir__ = lazy_exports(
    __name__,
    {"RESpTmpTracker": "re_sptmp", "RESpTmpConfig": "re_sptmp", "SelfCorrecting": "selfcorrect"},
)
