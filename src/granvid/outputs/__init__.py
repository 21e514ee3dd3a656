"""Small composable outputs for :func:`granvid.run.run`: each takes one
:class:`~granvid.run.Step` per frame (``write``) and, at the end, returns the ``summary.json``
keys it contributes, its files under ``"files"`` (``close``). A verb picks the ones it needs;
each is tested alone (``tests/test_outputs.py``).

* :class:`Table` — a CSV row (or rows) per frame from a function of the step;
* :class:`AnnotatedVideo` — an MP4 of what a function draws on each frame;
* :class:`TrackFile`, :class:`TrackerInfo`, :class:`MOTMeasures`, :class:`OTBMeasures` —
  track files in the source's pixels, the tracker's configuration, ground-truth measures;
* :class:`MaskFiles`, :class:`CDnetMeasures` — PNG masks, CDnet measures;
* :class:`ConceptFiles` — ``events.jsonl``, ``frames.csv``, ``objects.csv``, highlights;
* :class:`TrustFiles` — ``trust.csv`` (and ``frames.csv``, ``trust.png``), flagged frames;
* :class:`Descriptions` — ``descriptions.jsonl``/``.csv``, ``windows.csv`` (Z-numbers, ch. 6);
* :class:`TrackLives`, :class:`Report` — ``report.html`` from the other outputs' sections;
* :class:`EventDB` — events, snapshots and track summaries into the SQLite event database.

Compute packages never write files; everything that does lives here, in :mod:`granvid.io`
(the low-level writers) or in :mod:`granvid.iot` (alert sinks).
"""

from granvid.outputs.common import AnnotatedVideo, PictureFiles, Table, tracks_of
from granvid.outputs.concept import ConceptFiles
from granvid.outputs.describe import Descriptions
from granvid.outputs.events_db import EventDB
from granvid.outputs.report import Report, StageTimes, TrackLives
from granvid.outputs.segment import CDnetMeasures, MaskFiles
from granvid.outputs.tracks import MOTMeasures, OTBMeasures, TrackerInfo, TrackFile
from granvid.outputs.trust import TrustFiles

__all__ = [
    "AnnotatedVideo",
    "CDnetMeasures",
    "ConceptFiles",
    "Descriptions",
    "EventDB",
    "MOTMeasures",
    "MaskFiles",
    "OTBMeasures",
    "PictureFiles",
    "Report",
    "StageTimes",
    "Table",
    "TrackFile",
    "TrackLives",
    "TrackerInfo",
    "TrustFiles",
    "tracks_of",
]
