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


#: (module, the name of its phrase, the phrase said with the command line's flags), a phrase that
#: holds another before that other
_API_PHRASES = (("ebcage.options", "RAISE_LIMIT", "raise --max-memory (GB)"),
                ("ebcage.options", "SIMPLIFY_FILES", "ebcage import --max-vertices N"),
                ("ebcage.report.reading", "GIVE_SCENE", "give the scene with --scene SCENE"),
                ("ebcage.batch.store", "RESULTS_FOLDER", "the results folder --out "),
                ("ebcage.batch.store", "GIVE_OUT", "give --out FOLDER"),
                ("ebcage.batch.run", "LOCAL_CLUSTER", "leave out --scheduler for a local cluster"),
                ("ebcage.batch.run", "SCHEDULER", "--scheduler "),
                ("ebcage.batch.run", "TIMEOUT_NAME", "(--connect-timeout)"),
                ("ebcage.sim.inputs", "BAD_RATIOS", "bad --energy-ratio"),
                ("ebcage.sim.model", "GIVE_DIRECTION", "give the push direction (--direction VX,VY)"),
                ("ebcage.pushing", "PUSH_POTENTIAL", "--potential push:direction=0,1"),
                ("ebcage.importing.ros", "GIVE_PACKAGE_PATH", "give package_path=DIR or --package-path DIR"),
                ("ebcage.importing.ros", "PACKAGE_PATH_ENV", "--package-path"),  # the flag sets it
                ("ebcage.optimize.study", "OTHER_STUDY", "use another --study-name"),
                ("ebcage.studio.server", "PORT", "--port "))


def _command_module(argv: Optional[List[str]]) -> Optional[str]:
    """The module of the command ``argv`` runs (its first word), or None: no command, an option
    first (``--help``, ``--version``) or an unknown word, which the whole parser answers.
    """
    names = {module.rstrip("_"): module for module in COMMANDS}  # the command import is the module import_
    return names.get(argv[0]) if argv else None


def build_parser(argv: Optional[List[str]] = None) -> "Parser":
    """The parser of every command; given the command line ``argv``, of only the command it runs
    (so that a command imports only its own modules), unless it names none.
    """
    from ._common import Parser
    ap = Parser(prog="ebcage", description="Energy-bounded caging grasps for planar grippers (EBCS-2D).")
    ap.add_argument("--version", action="version", version=f"ebcage {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=Parser)
    only = _command_module(argv)
    for name in COMMANDS if only is None else (only,):
        importlib.import_module(f".{name}", __name__).register(sub)
    for command in sub.choices.values():  # every command may read ROS description packages
        command.add_argument("--package-path", metavar="DIR[:DIR]", default=None,
                             help="folders searched for ROS packages (package://NAME, $(find NAME)) after a "
                                  "file's package_path option and before ROS_PACKAGE_PATH")
    return ap


def _terminate(signum: int, frame: object) -> None:
    from .._workers import Terminated
    raise Terminated()


#: The Ctrl-Cs of the running command (noted by its SIGINT handler).
_CTRL_C: List[int] = []


def _ctrl_c(signum: int, frame: object) -> None:
    # raised as Python's own handler does, and noted: a library may turn a Ctrl-C that lands in
    # its import into another error (numpy: an ImportError naming a module it could not load),
    # or into one it takes for an optional module's absence and goes on
    _CTRL_C.append(signum)
    raise KeyboardInterrupt


def _interrupted(error: BaseException, written: List[str]) -> int:
    from .._workers import interrupt_status
    kept = f"kept {', '.join(written)} (complete); nothing else written" if written else "no result written"
    word, status = interrupt_status(error)  # SIGTERM 143, Ctrl-C 130, in every command
    print(f"ebcage: {word}; {kept}", file=sys.stderr)
    return status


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
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main_thread else None
    previous_int = signal.signal(signal.SIGINT, _ctrl_c) if in_main_thread and \
        signal.getsignal(signal.SIGINT) is signal.default_int_handler else None
    _CTRL_C.clear()
    try:
        from .._files import tracking_inputs
        from ._common import WRITTEN, check_outputs
        WRITTEN.clear()  # a second main() in one process says only what its own run wrote
        words = sys.argv[1:] if argv is None else list(argv)
        ap = build_parser(words)
        args = ap.parse_args(words)
        if _CTRL_C:  # the commands' modules are loaded: a Ctrl-C one of them swallowed stops here
            raise KeyboardInterrupt
        if not getattr(args, "func", None):
            ap.print_help()
            return EXIT_USAGE
        # no file the run reads, references included, is ever written over
        with _package_path(getattr(args, "package_path", None)), tracking_inputs():
            check_outputs(args, sys.modules[args.func.__module__])
            return args.func(args)
    except EbcageError as e:
        if _CTRL_C:  # a Ctrl-C in a command's own (late) import, taken for a missing optional module
            return _interrupted(KeyboardInterrupt(), WRITTEN)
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
        return _interrupted(e, WRITTEN)
    except MemoryError:
        print("ebcage: error: out of memory; take fewer samples", file=sys.stderr)
        return 1
    except Exception:
        if not _CTRL_C:
            raise
        return _interrupted(KeyboardInterrupt(), WRITTEN)  # an error a Ctrl-C caused
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if previous_int is not None:
            signal.signal(signal.SIGINT, previous_int)
