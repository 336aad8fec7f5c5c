"""``ebcage studio``: design a gripper interactively, with certified energies that update as
you drag (a local web page; Starlette and uvicorn, ``pip install 'ebcage[studio]'``).

The page edits a scene (its part's and gripper's library parameters or file options, the
potential, the part's pose and the run's options); on every change the server recomputes and
sends, stage by stage, the exact slices' certified cages, then the sampled complex's (what
``ebcage synth`` reports), then an escape path of the selected cage and its success
probability under pose noise (:mod:`ebcage.studio.compute`).  The server
(:mod:`ebcage.studio.server`) binds 127.0.0.1 only and serves plotly.js from the plotly
package: no CDN, it works offline.

This is a presentation leaf, above the report whose figures' code it reuses; only the CLI
imports it, lazily.

Examples
--------
>>> from ebcage.studio import Engine
>>> msgs = []
>>> Engine().run({"object": "hex", "gripper": "four-disc", "potential": "gravity",
...               "options": {"samples": 5000, "escape_time": 1, "trials": 200}}, msgs.append)
>>> slices = next(m for m in msgs if m["type"] == "slices")
>>> slices["cages"][0]["found_by"]
'slices'
"""

from __future__ import annotations

from typing import Any

from .._checks import need_extra
from ..errors import MissingExtra
from .compute import Engine
from .state import StudioState, describe_spec

__all__ = ["Engine", "StudioState", "describe_spec", "create_app", "serve", "MissingExtra"]


def _require() -> None:
    for module in ("starlette", "uvicorn", "websockets", "jinja2", "plotly"):
        need_extra(module, "report" if module in ("jinja2", "plotly") else "studio", "the studio")


def create_app(*args: Any, **kwargs: Any) -> Any:
    """The studio's Starlette app (see :func:`ebcage.studio.server.create_app`)."""
    _require()
    from .server import create_app as make
    return make(*args, **kwargs)


def serve(*args: Any, **kwargs: Any) -> None:
    """Run the studio's server (see :func:`ebcage.studio.server.serve`)."""
    _require()
    from .server import serve as run
    run(*args, **kwargs)
