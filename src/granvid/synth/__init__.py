"""Synthetic static-camera scenes with exact ground truth.

``make_scene("occlusion+noise", frames=150, seed=1)`` builds a :class:`Scene`; iterate it for
frames or ``scene.write(folder)`` for the on-disk layout described in :mod:`granvid.synth.scene`.
Exports are imported on first use (:mod:`granvid._lazy`): the CLI lists the scenarios without
loading the renderer.
"""

from granvid._lazy import lazy_exports

__all__ = ["SCENARIOS", "ObjectSpec", "Scene", "make_scene"]
__getattr__, __dir__ = lazy_exports(
    __name__, {n: "scenarios" if n in ("SCENARIOS", "ObjectSpec") else "scene" for n in __all__}
)
