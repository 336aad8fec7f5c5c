"""Reading a result file back for a report, with every problem either shown or one line.

A result of another ebcage version still gives a report, with the difference shown at the top;
a result without its scene (an old file) needs ``scene``; the full persistence diagram, which a
result file does not store, is recomputed by a rerun from the file's own seed and options
(deterministic whatever the thread count) and checked against the file's cages.

Examples
--------
>>> import json, tempfile, os
>>> from ebcage import synthesize
>>> from ebcage.library import scenes
>>> res = synthesize(scenes.load("cup"), samples=20_000, seed=1)
>>> with tempfile.TemporaryDirectory() as d:
...     _ = res.to_json(os.path.join(d, "r.json"))
...     back = read_result(os.path.join(d, "r.json"), rerun=False)
>>> len(back.result.cages) == len(res.cages), back.problems
(True, [])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

import numpy as np

from .._files import exists, located_sources, read_json
from .._version import __version__
from ..errors import SceneError, SoundnessError
from ..options import ComplexOptions
from ..results import Cage, Result
from ..scene import Scene
from ..synthesis.pipeline import CageComplex, synthesize
from ..tolerances import SAME_RESULT_ATOL, SAME_RESULT_RTOL
from .data import sha256_text

__all__ = ["ReadResult", "read_result", "result_from_doc", "file_hash", "read_simulation", "load_scene_spec",
           "options_of", "RUN_KEYS"]


@dataclass
class ReadResult:
    """A result read back: the :class:`Result` (``pairs`` from a rerun, else None), its JSON
    form ``doc`` with cleaned cages, the problems to show, and the input files' hashes.
    """

    result: Result
    doc: Dict[str, Any]
    problems: List[str] = field(default_factory=list)
    inputs: Dict[str, str] = field(default_factory=dict)
    rerun: Optional[str] = None  # what the rerun found, for the provenance


def file_hash(p: Path) -> str:
    """SHA-256 (hex) of a file's bytes, for the provenance."""
    import hashlib
    return hashlib.sha256(p.read_bytes()).hexdigest()


def load_scene_spec(spec: Union[str, Path]) -> Scene:
    """A scene file, or the name of a built-in scene."""
    from ..library import scenes
    p = Path(spec)
    if exists(p) or str(spec).endswith(".json"):
        return Scene.from_json(p)
    if str(spec) in scenes.names():
        return scenes.load(str(spec))
    raise SceneError(f"no scene file {str(spec)!r} and no built-in scene of that name")


def _same_cages(a: List[Dict[str, Any]], b: List[Cage]) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if not np.allclose(x["pose"], y.pose, rtol=SAME_RESULT_RTOL, atol=SAME_RESULT_ATOL):
            return False
        ex = math.inf if x.get("energy") is None else x["energy"]
        if not (ex == y.energy or math.isclose(ex, y.energy, rel_tol=SAME_RESULT_RTOL, abs_tol=SAME_RESULT_ATOL)):
            return False
    return True


#: How a result without its scene says to give one, in the API's name (``ebcage report`` says
#: ``--scene SCENE``).
GIVE_SCENE = "give the scene with scene=SCENE"


def read_result(path: Union[str, Path], scene: Union[None, str, Path, Scene] = None, rerun: bool = True,
                threads: int = 0) -> ReadResult:
    """Read a result JSON (``ebcage synth --out``) for a report.

    Parameters
    ----------
    path : path
    scene : Scene or path or built-in name, optional
        The scene, needed when the file has none (old results); when the file has one too and
        they differ, the given one is drawn and the difference is shown.
    rerun : bool
        Recompute the complex from the file's seed and options to get the whole persistence
        diagram (a result file keeps only the reported pairs).
    threads : int
        Threads of the rerun (the result does not depend on it).

    Raises
    ------
    SceneError
        One line, for a file that is not an ebcage result or has no usable scene.
    """
    p = Path(path)
    doc = located_sources(read_json(p, "result file"), p)
    return result_from_doc(doc, p.name, scene=scene, rerun=rerun, threads=threads,
                           inputs={f"result file {p.name} sha256": file_hash(p)})


def result_from_doc(doc: Any, name: str, scene: Union[None, str, Path, Scene] = None, rerun: bool = True,
                    threads: int = 0, inputs: Optional[Dict[str, str]] = None) -> ReadResult:
    """Like :func:`read_result`, from the parsed JSON ``doc``; ``name`` names it in messages."""
    if not isinstance(doc, dict) or "cages" not in doc:
        raise SceneError(f"{name}: not an ebcage result (needs 'cages'; write one with "
                         "'ebcage synth SCENE --out RESULT.json')")
    problems: List[str] = []
    inputs = dict(inputs or {})
    version = doc.get("ebcage")
    if version != __version__:
        problems.append(f"{name} was written by ebcage {version or '(unknown version)'}, this report by "
                        f"{__version__}: fields may differ; what could be read is shown")
    recorded = None
    if "scene" in doc:
        try:
            recorded = Scene.from_dict(doc["scene"])
        except SceneError as e:
            if scene is None:
                raise SceneError(f"{name}: scene: {e}") from None
            problems.append(f"{name}: its scene is unreadable ({e}); the given scene is drawn")
    if isinstance(scene, Scene):
        given = scene
    elif scene is not None:
        given = load_scene_spec(scene)
        sp = Path(scene)
        if exists(sp):
            inputs[f"scene file {sp.name} sha256"] = file_hash(sp)
    else:
        given = None
    if given is not None and recorded is not None and \
            sha256_text(str(given.to_dict())) != sha256_text(str(recorded.to_dict())):
        problems.append(f"the given scene differs from the one recorded in {name}; the given one is drawn")
    the_scene = given if given is not None else recorded
    if the_scene is None:
        raise SceneError(f"{name} has no 'scene' (an old result?): {GIVE_SCENE}")
    # Result.from_dict reads the cages (one-line errors); the drawn scene replaces the recorded one
    result = Result.from_dict(dict(doc, scene=the_scene.to_dict()), name)
    result.scene = the_scene
    doc = dict(doc, cages=[c.to_dict() for c in result.cages], timings=result.timings, stats=result.stats)
    out = ReadResult(result, doc, problems, inputs)
    if rerun:
        _rerun(out, name, threads)
    return out


#: The keys of a result file that give the options of its run.
RUN_KEYS = ("samples", "seed", "copies", "lambda", "eps", "nu", "filtration", "periodic")


def options_of(doc: Dict[str, Any], threads: int = 0) -> ComplexOptions:
    """The options of the run that wrote the result ``doc`` (its sampling region from its stats;
    a file without ``slices`` was written before the slice certificate, so without it).
    """
    stats: Dict[str, Any] = doc["stats"] if isinstance(doc.get("stats"), dict) else {}
    return ComplexOptions(samples=doc["samples"], seed=doc["seed"], copies=doc["copies"], lam=doc["lambda"],
                          eps=doc["eps"], nu=doc["nu"], filtration=doc["filtration"], periodic=doc["periodic"],
                          threads=threads, region=stats.get("region") or "reach", slices=doc.get("slices", 0),
                          slice_rounds=doc.get("slice_rounds", ComplexOptions.slice_rounds))


def _again(scene: Scene, doc: Dict[str, Any], threads: int) -> Result:
    """The run of ``doc`` again: a single pass, or, for a refined or anytime run, its first pass
    and then one refinement round per row of its history (the same draws, round by round).
    """
    opts, threshold = options_of(doc, threads), float(doc.get("threshold") or 0.0)
    rows: List[Any] = doc["history"] if isinstance(doc.get("history"), list) else []
    counts = [r.get("samples") for r in rows if isinstance(r, dict)]
    sizes = [n for n in counts if isinstance(n, int) and n > 0]
    if len(counts) < 2 or len(sizes) != len(counts) or sizes[-1] != doc["samples"]:
        return synthesize(scene, opts, threshold=threshold)
    cc = CageComplex(scene, opts.replace(samples=sizes[0]))
    for a, b in zip(sizes, sizes[1:]):
        cc.refine_round(b - a)
    return cc.cages(threshold=threshold)


def _rerun(out: ReadResult, name: str, threads: int) -> None:
    """Fill ``out.result.pairs`` by recomputing the complex, or say why not."""
    doc = out.doc
    if any("direction" in c for c in doc["cages"]) or doc.get("sweep"):
        out.rerun = "not rerun (a push sweep): the diagram shows the reported pairs only"
        return
    if any(doc.get(k) is None for k in RUN_KEYS):
        out.rerun = "not rerun (the file lacks the run's options): the diagram shows the reported pairs only"
        return
    try:
        again = _again(out.result.scene, doc, threads)
    except SoundnessError:
        raise  # a contradicted bound is a bug to report (exit 3), never a footnote
    except Exception as e:  # noqa: BLE001 - the rerun only adds the diagram's density; say why it is missing
        out.problems.append(f"rerunning {name} failed ({type(e).__name__}: {e}); the diagram shows the reported "
                            "pairs only")
        out.rerun = "rerun failed"
        return
    out.result.pairs = again.pairs
    if _same_cages(doc["cages"], again.cages):
        out.rerun = f"rerun from seed {doc['seed']}: the same {len(again.cages)} cage(s)"
    else:
        out.problems.append(f"rerunning {name} from its seed and options gave {len(again.cages)} cage(s) that differ "
                            f"from the file's {len(doc['cages'])}: the diagram's density is from the rerun")
        out.rerun = "rerun: different cages"


def read_simulation(path: Union[str, Path]) -> List[Dict[str, Any]]:
    """The rows of ``ebcage simulate --out`` (one line :class:`SceneError` otherwise)."""
    p = Path(path)
    d = read_json(p, "simulation file")
    rows = d.get("rows") if isinstance(d, dict) else None
    if not isinstance(rows, list) or not all(isinstance(r, dict) and "rate" in r for r in rows):
        raise SceneError(f"{p.name}: not an 'ebcage simulate --out' file (needs 'rows' with 'rate')")
    return rows
