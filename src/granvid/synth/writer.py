"""Writing a synthetic scene to disk (the layout of :mod:`granvid.synth.scene`): frames,
depth, instance masks, CDnet masks, MOTChallenge ground truth, ``gt.json``, ``seqinfo.ini``."""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from granvid.io.writers import MaskWriter
from granvid.synth.truth import _MOT_CLASS

if TYPE_CHECKING:
    from granvid.synth.scene import Scene

__all__ = ["write_scene"]


def write_scene(scene: Scene, out: str | os.PathLike[str], *, progress: bool = False) -> Path:
    """Write ``scene`` in the layout of :mod:`granvid.synth.scene`; returns the folder."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    frames_w = MaskWriter(root / "img1")
    depth_w = MaskWriter(root / "depth")
    inst_w = MaskWriter(root / "instances")
    cd_w = MaskWriter(root / "groundtruth", prefix="gt")
    it: Any = range(scene.cfg.frames)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc="synth", unit="frame")
    for t in it:
        rgb, d, inst = scene.render(t)
        p = frames_w.path_for(t + 1)
        cv2.imwrite(str(p), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        depth_w.write(t + 1, d)
        inst_w.write(t + 1, inst.astype(np.uint16))
        cd_w.write(t + 1, (inst > 0).astype(np.uint8) * 255)
    (root / "temporalROI.txt").write_text(f"1 {scene.cfg.frames}\n")
    (root / "gt").mkdir(exist_ok=True)
    with (
        open(root / "gt" / "gt.txt", "w") as fa,
        open(root / "gt" / "gt_visible.txt", "w") as fv,
    ):
        for t, recs in enumerate(scene.records):
            for r in recs:
                cls = _MOT_CLASS[r["kind"]]
                x, y, w, h = r["amodal"]
                consider = 0 if r["kind"] == "distractor" else 1  # MOT "consider" flag
                fa.write(
                    f"{t + 1},{r['id']},{x + 1:g},{y + 1:g},{w:g},{h:g},{consider},{cls},"
                    f"{r['visibility']:.4f}\n"
                )
                if r["visible"] is not None:
                    x, y, w, h = r["visible"]
                    fv.write(
                        f"{t + 1},{r['id']},{x + 1:g},{y + 1:g},{w:g},{h:g},{consider},"
                        f"{cls},{r['visibility']:.4f}\n"
                    )
    (root / "seqinfo.ini").write_text(
        "[Sequence]\n"
        f"name={root.name}\nimDir=img1\nframeRate={scene.cfg.fps:g}\n"
        f"seqLength={scene.cfg.frames}\nimWidth={scene.cfg.width}\n"
        f"imHeight={scene.cfg.height}\nimExt=.png\n"
    )
    payload = {
        "meta": scene.meta(),
        "objects": [asdict(o) | {"segments": [list(s) for s in o.segments]} for o in scene.objects],
        "frames": scene.records,
        "events": scene.events,
    }
    (root / "gt.json").write_text(json.dumps(payload, separators=(",", ":")) + "\n")
    return root
