import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.io import open_source
from granvid.io.writers import (
    SUMMARY_KEYS,
    CSVWriter,
    JSONLinesWriter,
    MaskWriter,
    VideoWriter,
    annotate,
    write_summary,
)
from granvid.types import Approximation, Box, Track, TrackState


def test_mask_round_trip(tmp_path):
    w = MaskWriter(tmp_path / "m", prefix="bin")
    m = np.zeros((8, 9), bool)
    m[2:4, 3:7] = True
    w.write(7, m)
    lab = np.arange(72, dtype=np.int32).reshape(8, 9) * 300
    w.write(8, lab)
    back = cv2.imread(str(tmp_path / "m" / "bin000007.png"), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(back > 0, m)
    back = cv2.imread(str(tmp_path / "m" / "bin000008.png"), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(back, lab)
    with pytest.raises(ParameterError):
        w.write(9, np.zeros((2, 2), np.float32))


def test_jsonl_and_csv_flush_as_they_go(tmp_path):
    j = JSONLinesWriter(tmp_path / "a.jsonl")
    j.write({"frame": np.int64(3), "x": np.float32(0.5), "box": Box(1, 2, 3, 4)})
    # readable before close: the writer flushed
    rec = json.loads((tmp_path / "a.jsonl").read_text().splitlines()[0])
    assert rec == {"frame": 3, "x": 0.5, "box": [1, 2, 3, 4]}
    c = CSVWriter(tmp_path / "t.csv", ["frame", "v"])
    c.write({"frame": 1, "v": 0.123456789})
    assert (tmp_path / "t.csv").read_text().splitlines() == ["frame,v", "1,0.123457"]
    j.close()
    c.close()


def test_summary_never_holds_nan(tmp_path):
    """A measure that is undefined (no ground-truth box: MOTA 0/0) is ``null``, never ``NaN``,
    which strict JSON readers reject."""
    data = {
        "MOTA": float("nan"),
        "IDF1": np.float64("nan"),
        "fps": float("inf"),
        "frames": 2,
        "metrics": {"Prcn": np.nan, "per": [1.0, np.nan]},
        "size": np.array([3, 4]),
    }
    p = write_summary(tmp_path, data)
    text = p.read_text()
    assert "NaN" not in text and "Infinity" not in text
    got = json.loads(text)
    assert got["MOTA"] is None and got["IDF1"] is None and got["fps"] is None
    assert got["metrics"] == {"Prcn": None, "per": [1.0, None]} and got["size"] == [3, 4]


def test_summary_keys_are_documented(tmp_path):
    p = write_summary(tmp_path, {"frames": 3, "fps": 10.0})
    from granvid import __version__

    assert json.loads(p.read_text()) == {"version": __version__, "frames": 3, "fps": 10.0}
    with pytest.raises(ParameterError, match="not documented"):
        write_summary(tmp_path, {"frame_count": 3})
    for k in (
        "frames",
        "fps",
        "seconds",
        "F",
        "Re",
        "Pr",
        "PWC",
        "mean_iou",
        "success_auc",
        "precision_20",
        "MOTA",
        "IDF1",
        "IDSW",
        "HOTA",
        "events",
        "highlights",
    ):
        assert k in SUMMARY_KEYS


def test_readme_documents_every_summary_key():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    missing = [k for k in SUMMARY_KEYS if f"`{k}`" not in readme]
    assert not missing, f"README does not document summary keys {missing}"


def test_annotate_draws_boxes_and_approximations():
    img = np.zeros((40, 50, 3), np.uint8)
    low = np.zeros((40, 50), bool)
    low[10:20, 10:20] = True
    up = np.zeros((40, 50), bool)
    up[8:22, 8:22] = True
    t = Track(1, Box(5, 5, 20, 20), TrackState.MOVING, Approximation(low, up))
    out = annotate(img, [t], frame_index=3)
    assert out[15, 15].sum() > 0  # lower approximation filled
    assert out[8, 15].sum() > 0  # upper outline
    assert out[5, 14].sum() > 0  # box edge
    assert out[30, 40].sum() == 0  # untouched elsewhere
    assert img.sum() == 0  # input not modified


def test_video_writer_survives_interruption(tmp_path):
    p = tmp_path / "cut.mp4"
    code = (
        "import os, numpy as np\n"
        "from granvid.io.writers import VideoWriter\n"
        f"w = VideoWriter({str(p)!r}, 10.0, (64, 48))\n"
        "for i in range(80):\n"
        "    w.write(np.full((48, 64, 3), i * 3, np.uint8))\n"
        "os._exit(0)\n"  # killed without close()
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    with open_source(p) as src:
        n = sum(1 for _ in src)
    assert n >= 40  # fragmented MP4: everything up to the last complete fragment is playable


def test_video_writer_rejects_wrong_size(tmp_path):
    with VideoWriter(tmp_path / "v.mp4", 5, (32, 24)) as w, pytest.raises(ParameterError):
        w.write(np.zeros((10, 10, 3), np.uint8))
    with pytest.raises(ParameterError):
        VideoWriter(tmp_path / "z.mp4", 0, (32, 24))
