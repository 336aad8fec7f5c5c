"""What the commands share: the parser class, argument types, option groups, scene loading
and output writing.  Nothing outside ``ebcage.cli`` imports this package.
"""

from __future__ import annotations

import argparse
import re
import sys
import types
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, List, NoReturn, Optional, Sequence, Tuple, Union

from .._files import check_output_path, exists, is_dir, is_file, json_text, lookup_error, note_input
from ..errors import EbcageError, ParameterError, SceneError
from ..options import FILTRATIONS, REGIONS, ComplexOptions

if TYPE_CHECKING:  # pragma: no cover - a command imports the library when it reads a scene
    from ..scene import Scene

EXIT_USAGE = 2


#: Figure formats accepted by --plot (matplotlib's writers), and animations by --animate.
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")
ANIMATION_SUFFIXES = (".gif",)
#: Files this process has written completely (what an interrupted run says it kept).
WRITTEN: List[str] = []
# a number, also in exponent notation ("-1e-05"), is a value, not an option
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line, with no usage dump, and which reads
    negative numbers in exponent notation (as result files write them) as values.
    """

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"ebcage: error: {message} (see 'ebcage {self.prog.split()[-1]} --help')\n"
                  if " " in self.prog else f"ebcage: error: {message}\n")


def int_at_least(minimum: int, what: str) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``, described as ``what`` in errors."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text}")
        return v
    return parse


positive_int = int_at_least(1, "a positive integer")
nonneg_int = int_at_least(0, "a non-negative integer")


def finite_float(text: str) -> float:
    """An argparse type: a finite number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
    return v


def add_run_options(p: argparse.ArgumentParser, samples: Optional[int] = None, cage_options: bool = True) -> None:
    """The options of the complex (:class:`~ebcage.options.ComplexOptions`) and --quiet;
    with ``cage_options`` also --threshold and --top (which choose the cages reported).
    ``samples`` replaces the options' default sample count (a sweep's, which runs many).
    """
    # the defaults are ComplexOptions' own (one source), and so is every "(default ...)" in the help
    o = ComplexOptions
    samples = o.samples if samples is None else samples
    p.add_argument("--samples", type=positive_int, default=samples, metavar="N",
                   help=f"poses drawn in total, refinement included (default {samples})")
    p.add_argument("--copies", type=nonneg_int, default=o.copies, metavar="R",
                   help=f"copies of the samples above and below along theta (default {o.copies})")
    p.add_argument("--seed", type=nonneg_int, default=o.seed, metavar="S", help=f"random seed (default {o.seed})")
    if cage_options:
        p.add_argument("--threshold", type=finite_float, default=0.0, metavar="U",
                       help="report cages with energy above U (default 0)")
        p.add_argument("--top", type=positive_int, default=None, metavar="K", help="keep the K best cages")
    p.add_argument("--lambda", dest="lam", type=finite_float, default=o.lam, metavar="L",
                   help=f"theta scale of the lift, z = L rho theta (default {o.lam:g})")
    p.add_argument("--eps", type=finite_float, default=None, help="depth margin (default 1e-9 of the workspace)")
    p.add_argument("--nu", type=finite_float, default=o.nu, help=f"radius factor in (0, 1] (default {o.nu})")
    p.add_argument("--filtration", choices=FILTRATIONS, default=o.filtration,
                   help="triangle values: cone (tightest), sharp (faster) or vertex (papers); "
                        f"default {o.filtration}")
    p.add_argument("--region", choices=REGIONS, default=o.region,
                   help="draw poses where the part can touch the gripper (reach) or in the whole "
                        f"workspace (default {o.region})")
    p.add_argument("--refine", type=nonneg_int, default=o.refine, metavar="R",
                   help=f"adaptive refinement rounds within the --samples budget (default {o.refine})")
    p.add_argument("--refine-share", type=finite_float, default=o.refine_share, metavar="F",
                   help=f"share of --samples drawn by the refinement rounds (default {o.refine_share})")
    p.add_argument("--slices", type=nonneg_int, default=o.slices, metavar="K",
                   help=f"slabs of the exact slice certificate, 0: off (default {o.slices})")
    p.add_argument("--slice-rounds", type=nonneg_int, default=o.slice_rounds, metavar="R",
                   help="rounds splitting the slabs where the best cages' escapes are decided "
                        f"(default {o.slice_rounds})")
    p.add_argument("--no-periodic", dest="periodic", action="store_false",
                   help="do not identify the theta copies (the papers' finite stack)")
    p.add_argument("--threads", type=nonneg_int, default=o.threads, help="threads (default: all cores)")
    p.add_argument("--max-memory", type=finite_float, default=None, metavar="GB",
                   help="refuse runs estimated above this memory (default 75%% of RAM)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def add_scene_options(p: argparse.ArgumentParser,
                      what: str = "scene JSON file, or the name of a built-in scene") -> None:
    p.add_argument("scene", nargs="?", help=what)
    p.add_argument("--object", metavar="PART", help="compose: a library part, e.g. hex or L:size=0.08")
    p.add_argument("--gripper", metavar="SPEC", help="compose: e.g. parallel-jaw:opening=0.12,finger_length=0.05")
    p.add_argument("--potential", metavar="SPEC", help="compose: none, gravity or push:direction=0,1 (default none)")
    p.add_argument("--save-scene", metavar="FILE.json", help="write the (composed) scene as JSON")


def complex_options(args: argparse.Namespace) -> ComplexOptions:
    """The :class:`ComplexOptions` of a command's arguments."""
    if args.max_memory is not None and args.max_memory <= 0:
        raise ParameterError(f"--max-memory must be positive, got {args.max_memory}")
    return ComplexOptions(samples=args.samples, seed=args.seed, copies=args.copies, lam=args.lam, eps=args.eps,
                          nu=args.nu, filtration=args.filtration, periodic=args.periodic, threads=args.threads,
                          max_memory=None if args.max_memory is None else args.max_memory * 1e9,
                          region=getattr(args, "region", ComplexOptions.region),
                          refine=getattr(args, "refine", ComplexOptions.refine),
                          refine_share=getattr(args, "refine_share", ComplexOptions.refine_share),
                          slices=getattr(args, "slices", ComplexOptions.slices),
                          slice_rounds=getattr(args, "slice_rounds", ComplexOptions.slice_rounds))


def progress_printer(quiet: bool) -> Optional[Callable[[str, float], None]]:
    """A ``progress(stage, seconds)`` callback printing one line per stage to stderr."""
    if quiet:
        return None

    def say(stage: str, seconds: float) -> None:
        print(f"  {stage:<14s}{seconds:8.3f} s", file=sys.stderr, flush=True)
    return say


def count_printer(label: str, quiet: bool) -> Optional[Callable[[int, int], None]]:
    """A ``progress(done, total)`` callback printing ``label done/total`` on one stderr line."""
    if quiet:
        return None

    def say(done: int, total: int) -> None:
        print(f"\r  {label}  {done}/{total}", end="\n" if done == total else "", file=sys.stderr, flush=True)
    return say


def load_scene(spec: str) -> "Scene":
    """A scene file (whose part and gripper may reference mesh, CAD or URDF files), or the name
    of a built-in scene.
    """
    from ..importing.compose import load_scene as load_scene_file
    from ..library import scenes
    if exists(spec) or spec.endswith(".json"):
        return load_scene_file(Path(spec))
    if spec in scenes.names():
        return scenes.load(spec)
    raise SceneError(f"no scene file {spec!r} and no built-in scene of that name "
                     f"(built-ins: {', '.join(scenes.names())})")


def scene_from_args(args: argparse.Namespace) -> "Scene":
    """The scene of a command: a file or built-in name, or --object/--gripper/--potential specs
    (library specs or files with options, e.g. ``--gripper hand.urdf:opening=0.06,height=0.01``).
    """
    from ..importing.compose import compose_scene as compose_any
    from ..library import parse_potential_spec
    specs = [getattr(args, k, None) for k in ("object", "gripper", "potential")]
    if any(specs) and getattr(args, "scene", None):
        # a scene with some of its parts replaced: --potential, --object or --gripper override it
        scene = load_scene(args.scene)
        if specs[0] or specs[1]:
            d = scene.to_dict()
            scene = compose_any(specs[0] or d["object"], specs[1] or d["gripper"], scene.potential,
                                name=scene.name)
        if specs[2]:
            scene = scene.with_potential(parse_potential_spec(specs[2], scene.mass))
    elif any(specs):
        if not (specs[0] and specs[1]):
            raise SceneError("--object and --gripper are both needed to compose a scene")
        scene = compose_any(specs[0], specs[1], specs[2] or "none")
    elif getattr(args, "scene", None):
        scene = load_scene(args.scene)
    else:
        raise SceneError("no scene: give a scene file or built-in name, or --object and --gripper")
    recheck_outputs()  # the files the scene references are known now
    if getattr(args, "save_scene", None):
        json_text(scene.to_dict(), args.save_scene)
        note_written(args.save_scene)
    return scene


def note_written(path: Any) -> None:
    """Record and announce a file written completely."""
    WRITTEN.append(str(path))
    print(f"wrote {path}")


def input_files(args: argparse.Namespace) -> List[str]:
    """The files a command reads (scene, result, part, gripper, poses and simulation files), for the
    clobber check; each is also recorded as an input of the run (see :func:`ebcage._files.note_input`).
    """
    out = []
    for key in ("scene", "result", "object", "gripper", "part", "batch", "file", "files", "poses_file", "simulation",
                "register"):
        for v in (getattr(args, key, None) or []) if isinstance(getattr(args, key, None), list) \
                else [getattr(args, key, None)]:
            if not isinstance(v, str):
                continue
            from ..importing._options import spec_file
            specs = [v] + v.split("+")
            for name in dict.fromkeys(specs + [spec_file(x) for x in specs]):  # a whole name first
                if name and is_file(name):
                    out.append(name)
                    note_input(name)
            if key in ("object", "gripper"):  # a URDF's includes and meshes, found as the import finds them
                out += _referenced(v)
    for key in ("summary", "result"):  # a batch results folder that is only read: its tables and results
        folder = getattr(args, key, None)
        if isinstance(folder, str) and is_dir(folder):
            from ..batch.store import folder_files
            for f in folder_files(folder):
                out.append(str(f))
                note_input(f)
    return out


def _referenced(spec: str) -> List[str]:
    from ..importing.compose import referenced_files
    try:
        files = [str(f) for f in referenced_files(spec)]
    except EbcageError:
        return []  # the import itself says what is missing
    for f in files:
        note_input(f)
    return files


#: The check of the current command's outputs, re-run once its inputs are all known.
_OUTPUT_CHECK: List[Callable[[], None]] = []


def recheck_outputs() -> None:
    """Check the outputs again against every input recorded so far (a scene's references, a URDF's
    meshes): called once a command has read its inputs, before it computes anything.
    """
    for check in _OUTPUT_CHECK[-1:]:
        check()


def check_outputs(args: argparse.Namespace, command: types.ModuleType) -> None:
    """Check every output path of a command before it computes anything.

    ``--out``, ``--save-scene`` (JSON), ``--plot`` (a figure format), ``--animate`` (GIF) and
    ``--video`` must be writable files that are not inputs of the run; a command whose
    module lists an option in ``OUTPUT_FOLDERS`` writes a folder there instead.
    """
    inputs = input_files(args)
    figure_options(args)  # --dpi and --size are checked here too
    folders = getattr(command, "OUTPUT_FOLDERS", ())
    rules = {"out": None, "save_scene": (".json",), "plot": PLOT_SUFFIXES, "animate": ANIMATION_SUFFIXES}
    for key, suffixes in rules.items():
        value = getattr(args, key, None)
        if value is None or key in folders:
            continue
        check_output_path(value, "--" + key.replace("_", "-"), inputs=inputs, suffixes=suffixes)
    _OUTPUT_CHECK[:] = [lambda: check_outputs(args, command)]  # this run's (main may run again in one process)
    for key in folders:
        value = getattr(args, key, None)
        if value == "":
            raise ParameterError(f"--{key.replace('_', '-')}: empty folder name")
        why = lookup_error(value) if value else None
        if why is not None:
            raise ParameterError(f"--{key.replace('_', '-')}: cannot write {value!r}: {why}")
        if value and exists(value) and not is_dir(value):
            raise ParameterError(f"--{key.replace('_', '-')}: {value!r} is a file, not a folder")


def add_connect_timeout_option(p: argparse.ArgumentParser) -> None:
    """--connect-timeout: the seconds a connection to --scheduler may take."""
    from ..batch.run import CONNECT_TIMEOUT
    p.add_argument("--connect-timeout", type=finite_float, default=CONNECT_TIMEOUT, metavar="SEC",
                   help=f"give up connecting to --scheduler after SEC seconds (default {CONNECT_TIMEOUT:g})")


def positive_options(args: argparse.Namespace, *names: str) -> None:
    """Refuse a value of the options ``names`` (attribute names) that is given and not positive."""
    for name in names:
        v = getattr(args, name, None)
        if v is not None and v <= 0:
            raise ParameterError(f"--{name.replace('_', '-')} must be positive, got {v:g}")


def size_pair(text: str) -> Union[str, Tuple[float, float]]:
    """An argparse type: ``W,H`` in inches, or ``single`` / ``double`` (a paper's column width)."""
    if text in ("single", "double"):
        return text
    try:
        w, h = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTH,HEIGHT in inches, got {text!r}") from None
    if not (0 < w <= 100 and 0 < h <= 100):
        raise argparse.ArgumentTypeError(f"figure size must be in (0, 100] inches, got {text!r}")
    return w, h


def add_style_option(p: argparse.ArgumentParser) -> None:
    """--style: the figures' style (ebcage.plotting.style_context)."""
    p.add_argument("--style", choices=("default", "paper"), default=None,
                   help="paper: column-width figures, 7-8 pt fonts embedded in PDF (Type 42), a colour-blind-safe "
                        "palette; write .pdf or .svg for vector output (see docs/guide/figures.md)")


def add_figure_options(p: argparse.ArgumentParser, panels: Sequence[str] = ()) -> None:
    """--dpi, --size, --style and (for figures with several panels) --panel."""
    from ..plotting._common import DEFAULT_DPI
    p.add_argument("--dpi", type=finite_float, default=DEFAULT_DPI,
                   help=f"resolution of raster figures (default {DEFAULT_DPI})")
    p.add_argument("--size", type=size_pair, default=None, metavar="W,H",
                   help="figure size in inches, or single / double (a paper's column width, 3.5 or 7.16 in)")
    add_style_option(p)
    if panels:
        p.add_argument("--panel", choices=panels, default=None,
                       help=f"draw one panel only ({', '.join(panels)}; default all)")


def figure_options(args: argparse.Namespace) -> dict:
    """Keyword arguments of a figure from --dpi, --size, --panel."""
    if getattr(args, "dpi", None) is not None and not 10 <= args.dpi <= 2400:
        raise ParameterError(f"--dpi must be in [10, 2400], got {args.dpi:g}")
    out = {k: getattr(args, k) for k in ("dpi", "size", "style") if getattr(args, k, None) is not None}
    if getattr(args, "panel", None):
        out["panels"] = (args.panel,)
    return out


def write_outputs(args: argparse.Namespace, result: Any) -> List[str]:
    """--out, --plot and (where the command has it) --animate; returns the paths written."""
    written = []
    for flag, write in (("out", "to_json"), ("plot", "plot"), ("animate", "animate")):
        target = getattr(args, flag, None)
        if target:
            if flag == "plot":
                result.plot(target, **figure_options(args))
            else:
                getattr(result, write)(target)
            note_written(target)
            written.append(target)
    return written
