"""``granvid serve``: the web dashboard over the event database and result folders.

:func:`create_app` builds the FastAPI application (:mod:`granvid.serve.app`); :func:`serve`
runs it on uvicorn; :class:`BackgroundServer` runs it beside ``granvid watch`` in one process.
"""

from granvid.serve.server import BackgroundServer, check_bind, serve

__all__ = ["create_app", "serve", "BackgroundServer", "check_bind"]


def create_app(*args, **kwargs):  # noqa: ANN002, ANN003, ANN201 - see granvid.serve.app
    from granvid.serve.app import create_app as make

    return make(*args, **kwargs)
