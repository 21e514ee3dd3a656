import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.types import Approximation, Box, Frame, iou_matrix, to_gray


def test_box_iou_known_values():
    a = Box(0, 0, 10, 10)
    b = Box(5, 0, 10, 10)
    # intersection 5x10 = 50, union 150
    assert a.iou(b) == pytest.approx(50 / 150)
    assert a.iou(a) == 1.0
    assert a.iou(Box(20, 20, 5, 5)) == 0.0
    assert Box(0, 0, 0, 0).iou(Box(0, 0, 0, 0)) == 0.0


def test_box_helpers():
    b = Box(2, 3, 4, 6)
    assert b.centroid == (4.0, 6.0)
    np.testing.assert_array_equal(b.corners, [[2, 3], [6, 3], [6, 9], [2, 9]])
    assert b.clip(5, 5) == Box(2, 3, 3, 2)
    assert Box(-5, -5, 3, 3).clip(10, 10).area == 0
    assert b.scale(0.5) == Box(1, 1.5, 2, 3)
    assert Box.from_xyxy(1, 2, 4, 8) == Box(1, 2, 3, 6)


def test_box_from_mask():
    m = np.zeros((10, 12), bool)
    m[2:5, 3:9] = True
    assert Box.from_mask(m) == Box(3, 2, 6, 3)
    assert Box.from_mask(np.zeros((4, 4), bool)) is None


def test_iou_matrix_matches_scalar(rng):
    a = rng.uniform(0, 50, (7, 4))
    b = rng.uniform(0, 50, (5, 4))
    m = iou_matrix(a, b)
    for i in range(7):
        for j in range(5):
            assert m[i, j] == pytest.approx(Box(*a[i]).iou(Box(*b[j])))


def test_iou_matrix_is_the_clipped_overlap_over_the_union(rng):
    # the compiled kernel against the expression it replaced, degenerate boxes included
    def numpy_iou(a, b):
        ax1, ay1 = a[:, :1] + a[:, 2:3], a[:, 1:2] + a[:, 3:4]
        iw = np.clip(np.minimum(ax1, b[:, 0] + b[:, 2]) - np.maximum(a[:, :1], b[:, 0]), 0, None)
        ih = np.clip(np.minimum(ay1, b[:, 1] + b[:, 3]) - np.maximum(a[:, 1:2], b[:, 1]), 0, None)
        area_a = np.clip(a[:, 2:3], 0, None) * np.clip(a[:, 3:4], 0, None)
        union = area_a + np.clip(b[:, 2], 0, None) * np.clip(b[:, 3], 0, None) - iw * ih
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(union > 0, iw * ih / union, 0.0)

    for _ in range(200):
        a, b = rng.uniform(-20, 80, (9, 4)), rng.uniform(-20, 80, (4, 4))
        a[::3, 2], b[::2, 3] = 0.0, -5.0  # empty and negative sides
        np.testing.assert_array_equal(iou_matrix(a, b), numpy_iou(a, b))
    assert iou_matrix(np.zeros((0, 4)), b).shape == (0, 4)
    assert iou_matrix([1, 2, 3, 4], [[1, 2, 3, 4]]).tolist() == [[1.0]]


def test_approximation_roughness_and_boundary():
    low = np.zeros((4, 4), bool)
    up = np.zeros((4, 4), bool)
    low[1, 1] = True
    up[1, 1:3] = True
    up[2, 1:3] = True
    ap = Approximation(low, up)
    assert ap.roughness == pytest.approx(1 - 1 / 4)
    assert ap.boundary.sum() == 3
    assert Approximation(np.zeros((2, 2)), np.zeros((2, 2))).roughness == 0.0
    with pytest.raises(ParameterError):
        Approximation(up, low)


def test_frame_validation_and_gray():
    img = np.zeros((4, 5, 3), np.uint8)
    img[..., 0] = 100
    f = Frame(0, 0.0, img)
    assert f.size == (5, 4)
    np.testing.assert_allclose(f.gray, 30.0)  # Y = 0.3 R
    with pytest.raises(ParameterError):
        Frame(0, 0.0, np.zeros((4, 5), np.uint8))
    with pytest.raises(ParameterError):
        Frame(0, 0.0, np.zeros((0, 5, 3), np.uint8))
    with pytest.raises(ParameterError):
        Frame(0, 0.0, img, depth=np.zeros((3, 3)))
    assert to_gray(np.full((2, 2, 3), 200, np.uint8))[0, 0] == pytest.approx(200.0, rel=1e-6)


def test_box_grown_about_its_centre():
    from granvid.types import Box

    b = Box(10, 20, 4, 8).grown(1.5)
    assert (b.x, b.y, b.w, b.h) == (9.0, 18.0, 6.0, 12.0)
    assert b.centroid == Box(10, 20, 4, 8).centroid


def test_to_gray_compiled_path_equals_the_array_expression():
    from granvid.types import to_gray

    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    f = img.astype(np.float32)
    expect = f[..., 0] * 0.3 + f[..., 1] * 0.59 + f[..., 2] * 0.11
    np.testing.assert_array_equal(to_gray(img), expect)  # bit-identical
    np.testing.assert_array_equal(to_gray(img[5:20, 3:40]), expect[5:20, 3:40])  # strided view
    np.testing.assert_array_equal(to_gray(f), expect)
