import numpy as np
import pytest

from granvid.errors import FormatError, SourceError
from granvid.io.groundtruth import (
    CDNET_MOTION,
    CDnetGroundTruth,
    read_mot,
    read_otb,
    read_synth,
    read_temporal_roi,
    read_vot,
    scale_boxes,
)
from granvid.io.writers import MOTWriter
from granvid.types import Box, Track
from tests.conftest import data_path


def test_tud_campus_counts():
    gt = read_mot(data_path("mot", "TUD-Campus", "gt", "gt.txt"))
    assert len(gt.frames) == 71
    assert len(gt.ids) == 8
    assert len(gt) == 359
    assert np.all(gt.visibility == 1.0)  # no visibility column in this file
    ids, boxes = gt.at(1)
    assert boxes.shape[1] == 4 and len(ids) == len(boxes)


def test_mot17_columns_read():
    root = data_path("trackeval_reference")
    files = sorted(root.rglob("MOT17-02*/gt/gt.txt"))
    if not files:
        pytest.skip("MOT17-02 gt.txt not in trackeval_reference")
    gt = read_mot(files[0])
    assert set(np.unique(gt.conf)) <= {0.0, 1.0}
    assert gt.cls.max() > 1  # MOT17 has distractor classes
    assert 0.0 <= gt.visibility.min() and gt.visibility.max() <= 1.0


def test_cdnet_dev_counts():
    gt = CDnetGroundTruth(data_path("cdnet_highway_dev"))
    assert len(gt) == 900
    assert gt.temporal_roi == (470, 900)
    assert len(gt.evaluable_frames()) == 431
    lab = gt.labels(500)
    assert lab.shape == (240, 320)
    assert set(np.unique(lab)) <= {0, 50, 85, 170, 255}
    assert (lab == CDNET_MOTION).any()
    assert gt.roi is not None and gt.roi.shape == (240, 320)


def test_otb_crossing_count():
    gt = read_otb(data_path("otb", "data", "Crossing", "groundtruth_rect.txt"))
    assert gt.shape == (120, 4)
    np.testing.assert_array_equal(gt[0], [205, 151, 17, 50])
    z = read_otb(data_path("otb", "data", "Crossing", "groundtruth_rect.txt"), zero_based=True)
    np.testing.assert_array_equal(z[0], [204, 150, 17, 50])


def test_otb_separators(tmp_path):
    p = tmp_path / "g.txt"
    p.write_text("1,2,3,4\n5\t6\t7\t8\n9 10 11 12\n13, 14,15 ,16\n")
    np.testing.assert_array_equal(read_otb(p)[:, 0], [1, 5, 9, 13])


def test_vot_polygon_to_box(tmp_path):
    p = tmp_path / "groundtruth.txt"
    p.write_text("10,20,30,40\n1,1,5,1,5,4,1,4\n")
    b = read_vot(p)
    np.testing.assert_array_equal(b, [[10, 20, 30, 40], [1, 1, 4, 3]])


@pytest.mark.parametrize(
    "content, line",
    [
        ("1,1,1,1,1,1\n2,2,abc,1,1,1\n", 2),
        ("1,1,1,1,1,1\n\n1,2,3\n", 3),
        ("0,1,1,1,1,1\n", 1),
        ("1,1,1,1,-4,1\n", 1),
        ("1,1,1,1,1,1\n1e30,1,1,1,1,1\n", 2),  # a corrupt frame number
        ("1,1e30,1,1,1,1\n", 1),  # a corrupt id
        ("1,1,nan,1,1,1\n", 1),
        ("1,3,1,1,1,1\n1,4,1,1,1,1\n1,3,5,5,1,1\n", 3),  # id 3 twice in frame 1
    ],
)
def test_malformed_mot_line_names_line(tmp_path, content, line):
    p = tmp_path / "gt.txt"
    p.write_text(content)
    with pytest.raises(FormatError, match=rf"gt.txt:{line}:"):
        read_mot(p)


def test_mot_detections_may_repeat_id_minus_one(tmp_path):
    p = tmp_path / "det.txt"
    p.write_text("1,-1,1,1,5,5,0.9\n1,-1,9,9,5,5,0.8\n")
    assert len(read_mot(p).frame) == 2


def test_malformed_otb_and_roi(tmp_path):
    p = tmp_path / "r.txt"
    p.write_text("1 2 3 4\n1 2 3\n")
    with pytest.raises(FormatError, match=r"r.txt:2:"):
        read_otb(p)
    roi = tmp_path / "temporalROI.txt"
    roi.write_text("900 470\n")
    with pytest.raises(FormatError):
        read_temporal_roi(roi)
    with pytest.raises(SourceError, match="no such file"):
        read_mot(tmp_path / "missing.txt")


def test_mot_round_trip(tmp_path):
    p = tmp_path / "pred.txt"
    with MOTWriter(p) as w:
        w.write(0, [Track(3, Box(1.5, 2, 10, 20), score=0.5), Track(4, Box(0, 0, 1, 1))])
        w.write(1, [(3, Box(2.5, 2, 10, 20), 0.75)])
    t = read_mot(p)
    np.testing.assert_array_equal(t.frame, [1, 1, 2])
    np.testing.assert_array_equal(t.id, [3, 4, 3])
    np.testing.assert_allclose(t.boxes[0], [1.5, 2, 10, 20])
    np.testing.assert_allclose(t.conf, [0.5, 1.0, 0.75])


def test_scale_boxes():
    b = scale_boxes(np.array([[10, 20, 30, 40]]), 0.5, 0.25)
    np.testing.assert_array_equal(b, [[5, 5, 15, 10]])


def test_synth_readers_agree(scene_dir):
    gt = read_synth(scene_dir)
    mot = read_mot(scene_dir / "gt" / "gt.txt", zero_based=True)
    n_records = sum(len(r) for r in gt.records)
    assert len(mot) == n_records
    first = gt.records[0][0]
    ids, boxes = mot.at(1)
    np.testing.assert_allclose(boxes[list(ids).index(first["id"])], first["amodal"])
    cd = CDnetGroundTruth(scene_dir)
    assert len(cd) == gt.frame_count and cd.temporal_roi == (1, gt.frame_count)
    inst = gt.instance_mask(5)
    np.testing.assert_array_equal(cd.labels(6) == 255, inst > 0)


def test_cdnet_boxes_are_the_mask_components(tmp_path):
    import cv2

    (tmp_path / "groundtruth").mkdir()
    m = np.zeros((40, 60), np.uint8)
    m[5:15, 10:30] = 255  # 200 px
    m[30:33, 50:53] = 255  # 9 px: below min_area
    m[20:30, 40:45] = 50  # shadow: not a moving object
    cv2.imwrite(str(tmp_path / "groundtruth" / "gt000001.png"), m)
    cd = CDnetGroundTruth(tmp_path)
    np.testing.assert_array_equal(cd.boxes(1), [[10, 5, 20, 10]])
    assert len(cd.boxes(1, min_area=5)) == 2
    # half size, nearest neighbour (destination row i samples source row 2i)
    np.testing.assert_array_equal(cd.boxes(1, size=(30, 20), min_area=5), [[5, 3, 10, 5]])
