"""Corrupt inputs never escape as anything but a one-line granvid error.

Mutated bytes (flipped, cut, spliced) of a real H.264 MP4, a PNG frame, a MOTChallenge and an
OTB ground truth go through :func:`granvid.io.open_source` (opening and reading every frame)
and the ground-truth readers; the only exception allowed out is a
:class:`~granvid.errors.GranvidError`. Hypothesis drives the mutations, derandomized and
bounded, so the suite stays deterministic and quick.
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granvid.errors import GranvidError
from granvid.io import open_source
from granvid.io.groundtruth import read_mot, read_otb
from granvid.io.writers import VideoWriter

FUZZ = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

#: a mutation: flip some bytes (position as a share of the length, new value), then maybe cut
MUTATION = st.tuples(
    st.lists(st.tuples(st.floats(0, 1), st.integers(0, 255)), min_size=1, max_size=12),
    st.one_of(st.none(), st.floats(0.05, 1)),
)


def _mutate(data: bytes, mutation) -> bytes:
    flips, cut = mutation
    b = bytearray(data)
    for where, value in flips:
        b[min(int(where * len(b)), len(b) - 1)] = value
    if cut is not None:
        b = b[: max(1, int(cut * len(b)))]
    return bytes(b)


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    import cv2

    d = tmp_path_factory.mktemp("fuzz")
    rng = np.random.default_rng(0)
    with VideoWriter(d / "v.mp4", 10.0, (48, 32)) as w:
        for _ in range(8):
            w.write(rng.integers(0, 255, (32, 48, 3), dtype=np.uint8))
    cv2.imwrite(str(d / "f.png"), rng.integers(0, 255, (32, 48, 3), dtype=np.uint8))
    mot = "".join(f"{f},{i},{10 + f},{5 + i},8,12,1,1,1\n" for f in range(1, 9) for i in (1, 2))
    otb = "".join(f"{10 + f},5,8,12\n" for f in range(8))
    return {
        "mp4": (d / "v.mp4").read_bytes(),
        "png": (d / "f.png").read_bytes(),
        "mot": mot.encode(),
        "otb": otb.encode(),
    }


def _read_all(path) -> None:
    with open_source(path) as src:
        for _ in src:
            pass


def _only_granvid_errors(fn, *args) -> None:
    try:
        fn(*args)
    except GranvidError as exc:
        assert "\n" not in str(exc).strip(), f"a multi-line error: {exc!r}"


@FUZZ
@given(mutation=MUTATION)
def test_a_corrupt_video_is_a_granvid_error(samples, tmp_path, mutation):
    p = tmp_path / "v.mp4"
    p.write_bytes(_mutate(samples["mp4"], mutation))
    _only_granvid_errors(_read_all, p)


@FUZZ
@given(mutation=MUTATION)
def test_a_corrupt_frame_image_is_a_granvid_error(samples, tmp_path, mutation):
    d = tmp_path / "seq"
    d.mkdir(exist_ok=True)
    (d / "000001.png").write_bytes(_mutate(samples["png"], mutation))
    _only_granvid_errors(_read_all, d)
    _only_granvid_errors(_read_all, d / "000001.png")


@FUZZ
@given(mutation=MUTATION)
def test_corrupt_ground_truth_is_a_granvid_error(samples, tmp_path, mutation):
    for kind, reader in (("mot", read_mot), ("otb", read_otb)):
        p = tmp_path / f"{kind}.txt"
        p.write_bytes(_mutate(samples[kind], mutation))
        _only_granvid_errors(reader, p)


def test_names_that_are_not_utf8_and_binary_ground_truth(samples, tmp_path):
    """A file name that is not UTF-8 (OpenCV would crash on it) and a binary file given as
    ground truth are one-line errors; frames with such names still read."""
    bad = os.path.join(os.fsencode(tmp_path), b"v\xff.mp4")
    with open(bad, "wb") as fh:
        fh.write(samples["mp4"])
    with pytest.raises(GranvidError, match="not valid UTF-8"):
        open_source(os.fsdecode(bad))
    seq = os.path.join(os.fsencode(tmp_path), b"seq\xfe")
    os.mkdir(seq)
    with open(os.path.join(seq, b"000001.png"), "wb") as fh:
        fh.write(samples["png"])
    with open_source(os.fsdecode(seq)) as src:
        assert [f.image.shape for f in src] == [(32, 48, 3)]
    gt = tmp_path / "gt.txt"
    gt.write_bytes(samples["png"])
    with pytest.raises(GranvidError, match="not a text file"):
        read_mot(gt)
