"""Trackers: RE-SpTmp (ch. 2, partially supervised), NRFT (ch. 4, unsupervised)."""

from granvid.track.re_sptmp import RESpTmpConfig, RESpTmpTracker
from granvid.track.selfcorrect import SelfCorrecting

__all__ = ["RESpTmpTracker", "RESpTmpConfig", "SelfCorrecting"]
