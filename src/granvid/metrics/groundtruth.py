"""Every measure that needs ground truth, in one place (book §5.2; issue 6's
``granvid.metrics.groundtruth``). The implementations live by family:

* :mod:`granvid.metrics.mot` — :class:`MOTAccumulator`: CLEAR MOT (MOTA, MOTP, FP, FN, IDSW,
  FRAG, MT/PT/ML, precision, recall) and identity measures (IDF1, IDP, IDR) with
  py-motmetrics' rules, plus OTE, TRDR, FAR, TDR (Black et al. 2003), MODA, MODP (Kasturi et al.
  2009), IDC (Yin et al. 2007), METE and MELT (Nawaz et al. 2014) on the same matches;
* :mod:`granvid.metrics.hota` — :class:`HOTAAccumulator` (HOTA, DetA, AssA, LocA, … with
  TrackEval's rules) and the MOT17 preprocessing;
* :mod:`granvid.metrics.tracking` — OTB one-pass evaluation (mean IoU, success curve and AUC,
  precision curve, precision@20, errorNum), IoU, centroid distance, corner RMSE;
* :mod:`granvid.metrics.segmentation` — CDnet measures and pixel precision / recall / F.
"""

from granvid.metrics.hota import HOTAAccumulator, hota_from_tables, mot_preprocess
from granvid.metrics.mot import MOT_METRIC_NAMES, MOTAccumulator, combine, mot_metrics
from granvid.metrics.segmentation import CDnetAccumulator, pixel_prf
from granvid.metrics.tracking import (
    OTBResult,
    centroid_distance,
    corner_rmse,
    otb_center_error,
    otb_ope,
    otb_overlap,
)

__all__ = [
    "MOTAccumulator",
    "MOT_METRIC_NAMES",
    "combine",
    "mot_metrics",
    "HOTAAccumulator",
    "hota_from_tables",
    "mot_preprocess",
    "OTBResult",
    "otb_ope",
    "otb_overlap",
    "otb_center_error",
    "centroid_distance",
    "corner_rmse",
    "CDnetAccumulator",
    "pixel_prf",
]
