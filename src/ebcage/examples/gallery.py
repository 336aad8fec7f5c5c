"""The figure gallery of docs/guide/figures.md: one PNG per figure kind, on scenes that crowd
them (nine cages side by side under a long file name, a complete cage, a batch with a grid,
a design study), in the default and the paper style.

Run: ``python -m ebcage.examples.gallery [OUT_DIR]`` (default ``docs/gallery``); about a minute
on one core (the design study takes most of it).  Every figure is the one the command in the
guide writes, with the same options.
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import List

LONG_NAME = "bracket_assembly_left_revision_17_exported_from_cad.stl in comb_gripper_v2.dxf"


def comb_scene():
    """Nine pockets side by side under gravity: nine cages of equal energy, close together."""
    import shapely

    from ebcage.importing import compose_scene
    teeth = [shapely.box(-0.09 + 0.02 * k, 0.0, -0.085 + 0.02 * k, 0.03) for k in range(10)]
    comb = shapely.union_all([shapely.box(-0.09, -0.01, 0.095, 0.0)] + teeth)
    scene = compose_scene(shapely.Point(0, 0).buffer(0.006, 8), comb, "gravity")
    return dataclasses.replace(scene, name=LONG_NAME)


def main(out_dir: str = "docs/gallery") -> List[Path]:
    """Write the gallery's figures into ``out_dir``; returns their paths."""
    import matplotlib
    matplotlib.use("Agg")

    import ebcage
    from ebcage.batch.run import run
    from ebcage.library import scenes
    from ebcage.optimize.study import Problem, run_study
    from ebcage.optimize.winner import bracket
    from ebcage.plotting.batch import plot_batch_summary
    from ebcage.plotting.optimize import plot_design, plot_history
    from ebcage.plotting.scene import plot_scene_preview

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: List[Path] = []

    def note(name: str) -> Path:
        written.append(out / name)
        return out / name

    comb = ebcage.synthesize(comb_scene(), samples=30_000, seed=1)
    comb.plot(note("cages-and-diagram.png"), top=9)
    comb.plot(note("cages-and-diagram-paper.png"), top=9, style="paper")
    ring = ebcage.synthesize(scenes.load("ring"), samples=20_000, seed=1)
    ring.plot(note("complete-cage.png"), style="paper", size="single", panels=("diagram",))
    plot_scene_preview(scenes.load("v-push"), note("scene-preview.png"))
    cup = ebcage.synthesize(scenes.load("cup"), samples=20_000, seed=0)
    ebcage.analyze(cup.scene, cup.cages[0].pose, samples=20_000, seed=0, time_limit=5).plot(
        note("escape-path.png"), style="paper")
    with tempfile.TemporaryDirectory() as d:
        spec = {"name": "gallery", "seed": 3, "parts": ["hex", "L", "tri1"], "grippers": ["parallel-jaw", "zymark"],
                "potentials": ["gravity"], "grid": {"gripper.opening": [0.12, 0.14]},
                "options": {"samples": 6000, "filtration": "sharp"}}
        with ThreadPoolExecutor(1) as ex:
            run(spec, ex, out=Path(d) / "results", isolate=False)
        plot_batch_summary(Path(d) / "results", note("batch-summary.png"))
        plot_batch_summary(Path(d) / "results", note("batch-summary-paper.png"), style="paper")
    problem = Problem("parallel-jaw", None, parts=["hex", "L"], potential="gravity", samples=8000, seed=0)
    study = run_study(problem, 4, seed=0, threads=1)
    plot_history(study, note("optimize-history.png"))
    if study.best_params is not None:  # a feasible design was found
        plot_design(bracket(problem, study.best_params, time_limit=2, seed=0, simulate=False),
                    note("optimize-best.png"), title=study.best_spec or "")
    for path in written:
        print(f"wrote {path}")
    return written


if __name__ == "__main__":  # pragma: no cover
    main(*sys.argv[1:2])
