"""The granulations' fills write their queues and stacks to the last entry on extreme frames
(a frame that is one granule, a change over the whole frame, noise): run them with numba's
bounds checking on (a fresh process; compiled apart from the cache), where a write past a
scratch buffer raises instead of corrupting memory silently."""

import os
import subprocess
import sys

import pytest

SCRIPT = r"""
import numpy as np
from granvid.granules import SpatioColor
from granvid.granules.motion import MotionGranulator

rng = np.random.default_rng(0)
frames = [
    np.full((23, 31, 3), 90, np.uint8),  # one granule: the fill's stack at its deepest
    rng.integers(0, 256, (23, 31, 3)).astype(np.uint8),  # one-pixel granules
    np.tile((np.arange(31) * 8 % 256).astype(np.uint8)[None, :, None], (23, 1, 3)),  # stripes
]
for conn in (4, 8):
    for f in frames:
        a = SpatioColor(30, connectivity=conn)(f)
        b = SpatioColor(30, connectivity=conn)(f.astype(np.float32))
        assert a.n == b.n and (a.labels == b.labels).all()
mg = MotionGranulator(P_max=3, min_size=1)
noise = rng.uniform(0, 99, (3, 12, 17)).astype(np.float32)
for tv in (np.full((3, 12, 17), 50, np.float32), noise):
    mg.granulate(tv, 5.0)
print("ok")
"""


@pytest.mark.slow
def test_fills_stay_inside_their_buffers(tmp_path):
    env = dict(os.environ, NUMBA_BOUNDSCHECK="1", NUMBA_CACHE_DIR=str(tmp_path))
    run = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]
