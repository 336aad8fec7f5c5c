"""The command-line tool ``ebcage``: one module per command, sharing ``_common``.

Nothing outside this package imports it; it is the top of the layering.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import signal
import sys
import threading
from typing import TYPE_CHECKING, Iterator, List, Optional

from .._version import __version__
from ..errors import EbcageError, SoundnessError

if TYPE_CHECKING:  # pragma: no cover
    from ._common import Parser

__all__ = ["main", "build_parser"]

#: The commands' modules, in the order ``ebcage --help`` lists them.
COMMANDS = ("synth", "demo", "push", "analyze", "sweep", "simulate", "robustness", "batch", "optimize", "report",
            "studio", "import_", "show", "scenes")
EXIT_USAGE = 2
EXIT_SOUNDNESS = 3


def in_flags(message: str) -> str:
    """A library message with the API's names and units said as the command line's flags
    (``max_memory`` in bytes is ``--max-memory`` in GB here).
    """
    # a phrase can only be in the message if the module that says it was loaded (and importing it
    # here could fail for want of an optional extra)
    for module, phrase, flag in _API_PHRASES:
        api = getattr(sys.modules.get(module), phrase, None)
        if api:
            message = message.replace(api, flag)
    return message


#: (module, the name of its phrase, the phrase said with the command line's flags)
_API_PHRASES = (("ebcage.options", "RAISE_LIMIT", "raise --max-memory (GB)"),
                ("ebcage.report.reading", "GIVE_SCENE", "give the scene with --scene SCENE"))


def build_parser() -> "Parser":
    from ._common import Parser
    ap = Parser(prog="ebcage", description="Energy-bounded caging grasps for planar grippers (EBCS-2D).")
    ap.add_argument("--version", action="version", version=f"ebcage {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=Parser)
    for name in COMMANDS:
        importlib.import_module(f".{name}", __name__).register(sub)
    for command in sub.choices.values():  # every command may read ROS description packages
        command.add_argument("--package-path", metavar="DIR[:DIR]", default=None,
                             help="folders searched for ROS packages (package://NAME, $(find NAME)) after a "
                                  "file's package_path option and before ROS_PACKAGE_PATH")
    return ap


def _terminate(signum: int, frame: object) -> None:
    from .._workers import Terminated
    raise Terminated()


@contextlib.contextmanager
def _package_path(dirs: Optional[str]) -> Iterator[None]:
    """``--package-path`` for the run: the environment variable the importer reads (worker processes inherit it)."""
    if dirs is None:
        yield
        return
    from ..importing.ros import PACKAGE_PATH_ENV
    before = os.environ.get(PACKAGE_PATH_ENV)
    os.environ[PACKAGE_PATH_ENV] = dirs
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(PACKAGE_PATH_ENV, None)
        else:
            os.environ[PACKAGE_PATH_ENV] = before


def main(argv: Optional[List[str]] = None) -> int:
    # everything, the imports of the commands included, runs inside the handlers below
    WRITTEN: List[str] = []
    # SIGTERM ends the run as a Ctrl-C does: workers ended and waited for, outputs complete or absent
    previous = signal.signal(signal.SIGTERM, _terminate) if threading.current_thread() is threading.main_thread() \
        else None
    try:
        from .._files import tracking_inputs
        from ._common import WRITTEN, check_outputs
        ap = build_parser()
        args = ap.parse_args(argv)
        if not getattr(args, "func", None):
            ap.print_help()
            return EXIT_USAGE
        # no file the run reads, references included, is ever written over
        with _package_path(getattr(args, "package_path", None)), tracking_inputs():
            check_outputs(args, sys.modules[args.func.__module__])
            return args.func(args)
    except EbcageError as e:
        # text from a file (a name, a value) may hold undecodable bytes: shown escaped, on one line
        message = in_flags(str(e)).encode("utf-8", "backslashreplace").decode("utf-8").replace("\n", " ")
        print(f"ebcage: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except SoundnessError as e:
        print(f"ebcage: soundness violation (a bug, please report it): {e}", file=sys.stderr)
        return EXIT_SOUNDNESS
    except BrokenPipeError:  # output piped into e.g. head
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt as e:
        kept = f"kept {', '.join(WRITTEN)} (complete); nothing else written" if WRITTEN else "no result written"
        terminated = type(e).__name__ == "Terminated"
        print(f"ebcage: {'terminated' if terminated else 'interrupted'}; {kept}", file=sys.stderr)
        return 143 if terminated else 130
    except MemoryError:
        print("ebcage: error: out of memory; take fewer samples", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
