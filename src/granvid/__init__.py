"""granvid — granular video computing with rough sets."""

__version__ = "0.1.0"


def analyze(source, **kwargs):  # noqa: ANN001, ANN003, ANN201 - a thin lazy re-export
    """The main job, one result per frame: :func:`granvid.pipeline.analyze` (imported on first
    use so ``import granvid`` stays light)."""
    from granvid.pipeline import analyze as _analyze

    return _analyze(source, **kwargs)
