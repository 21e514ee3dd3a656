"""The benchmark harness: MOG2 and a method measured in pairs."""

import itertools

import numpy as np
import pytest

import granvid.bench as bench


def test_paired_ms_reports_the_round_with_the_median_ratio(monkeypatch):
    # scripted clocks: MOG2 takes 1, 4, 2, 8, 3 ms a frame in the five rounds, the method
    # 10 ms a frame in every round; ratios 10, 2.5, 5, 1.25, 3.33 -> the median round is MOG2's 3
    mog = iter([1.0, 4.0, 2.0, 8.0, 3.0])
    monkeypatch.setattr(bench, "mog2_ms", lambda frames, repeat=1: next(mog))
    ticks = itertools.count(0.0, 0.02)  # perf_counter: each call 20 ms later than the last
    monkeypatch.setattr(bench.time, "perf_counter", lambda: next(ticks))
    frames = [np.zeros((4, 4, 3), np.uint8)] * 2
    ms, mog_ms = bench.paired_ms(lambda: None, frames, repeat=5)
    assert ms == pytest.approx(10.0) and mog_ms == 3.0  # 20 ms over two frames, its own MOG2
