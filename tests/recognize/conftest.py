"""Fixtures of the ch. 6 tests."""

import pytest


@pytest.fixture(scope="session")
def scene(tmp_path_factory):
    """The synthetic ``appear`` scene, seed 3 (held back from the recognizer's training), 40
    frames, written to disk: walkers that enter one after another."""
    from granvid.synth import make_scene

    d = tmp_path_factory.mktemp("appear") / "s"
    make_scene("appear", frames=40, seed=3).write(d)
    return d
