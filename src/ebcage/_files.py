"""Reading and writing files: nothing partial, nothing clobbered, nothing lost.

Writes are atomic: the data go to a temporary file beside the target (named
``.NAME.PID.ebcage-tmp-XXXX``), are flushed to disk, and the file is renamed into place, so an
interrupted run leaves either the old file or the new one.  New files get the permissions the
umask allows (as any tool's); a replaced file keeps its mode.  A symbolic link is followed: the
file it points to is replaced, the link stays.  A path that exists and is not a regular file (a
directory, a device, a FIFO) is refused, and so is writing over an input file.  Temporary files
left by a killed writer (whose process no longer runs) are removed by the next write beside them.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_text_atomic(d / "a.json", "{}")
>>> check_output_path(d, "--out")
Traceback (most recent call last):
...
ebcage.errors.ParameterError: --out: ... is a directory, not a file
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import stat
import tempfile
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, Iterator, List, Optional, Sequence, Set, Tuple, Union

from .errors import ParameterError, SceneError

__all__ = ["write_text_atomic", "write_bytes_atomic", "read_json", "json_text", "check_output_path", "check_input_file",
           "MAX_INPUT_BYTES", "tracking_inputs", "note_input", "inputs_read", "safe_name", "confined", "is_file",
           "exists", "is_dir", "lookup_error"]

PathLike = Union[str, Path]
_TEMP_MARK = ".ebcage-tmp-"
#: Input files larger than this are refused (a scene or result file is a few MB at most).
MAX_INPUT_BYTES = 1 << 30


# The files read by this run, when a command tracks them (see tracking_inputs): resolved paths
# and (device, inode) pairs.  None when nothing tracks (plain library use).
_READ: Optional[Tuple[Set[str], Set[Tuple[int, int]]]] = None
#: A name taken from data (a job id, a file name in a table) that may become a file name.
_SAFE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+=,@-]{0,199}$")


def is_file(path: Any) -> bool:
    """Whether ``path`` names an existing regular file; False, not an error, for a name the
    system cannot look up (a gripper spec with many joints can be longer than a file name may be).

    Examples
    --------
    >>> is_file("robot.urdf:joints=" + "j:0.1;" * 60), is_file(__file__)
    (False, True)
    """
    try:
        return Path(path).is_file()
    except (OSError, ValueError):  # ENAMETOOLONG, a NUL byte
        return False


def exists(path: Any) -> bool:
    """Whether ``path`` exists (anything: a file, a folder, ...); False for a name the system
    cannot look up, as :func:`is_file`.
    """
    try:
        return Path(path).exists()
    except (OSError, ValueError):
        return False


def lookup_error(path: Any) -> Optional[str]:
    """Why the system cannot look ``path`` up (``"File name too long"``, a NUL byte, ...), or None
    when it can (whether or not anything is there): a name to refuse before any work is done.

    Examples
    --------
    >>> lookup_error("a" * 5000), lookup_error("no-such-file.json")
    ('File name too long', None)
    """
    try:
        os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except ValueError:
        return "a NUL byte in the name"
    except OSError as e:
        return e.strerror or str(e)
    except TypeError:
        return None  # not a path at all: the caller's own check names it
    return None


def is_dir(path: Any) -> bool:
    """Whether ``path`` names an existing folder; False for a name the system cannot look up, as
    :func:`is_file`.
    """
    try:
        return Path(path).is_dir()
    except (OSError, ValueError):
        return False


@contextlib.contextmanager
def tracking_inputs() -> Iterator[None]:
    """Record every file the importers read (:func:`note_input`) while the block runs; the writers
    of this module refuse to write over any of them.  The command-line tool runs in one.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "part.stl"
    >>> _ = f.write_text("solid")
    >>> with tracking_inputs():
    ...     note_input(f)
    ...     write_text_atomic(f, "x")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: ... is an input of this run; refusing to overwrite it
    """
    global _READ
    previous, _READ = _READ, (set(), set())
    try:
        yield
    finally:
        _READ = previous


def note_input(path: PathLike) -> None:
    """Record ``path`` as read by this run (a no-op outside :func:`tracking_inputs`)."""
    if _READ is None:
        return
    _READ[0].add(os.path.realpath(os.fspath(path)))
    try:
        st = os.stat(path)
        _READ[1].add((st.st_dev, st.st_ino))
    except OSError:
        pass


def inputs_read() -> List[str]:
    """The resolved paths recorded by :func:`note_input` in the current tracking block."""
    return sorted(_READ[0]) if _READ is not None else []


def _is_input(target: Path, inputs: Iterable[PathLike]) -> bool:
    """``target`` is one of ``inputs`` or of the recorded inputs (same resolved path or inode)."""
    real = os.path.realpath(target)
    try:
        st = os.stat(target)
        key: Optional[Tuple[int, int]] = (st.st_dev, st.st_ino)
    except OSError:
        key = None
    if _READ is not None and (real in _READ[0] or key in _READ[1]):
        return True
    for src in inputs:
        if os.path.realpath(os.fspath(src)) == real:
            return True
        try:
            if key is not None and os.path.samefile(target, src):
                return True
        except OSError:
            continue
    return False


def safe_name(name: Any, what: str = "name") -> str:
    """``name`` if it is safe as one file name (letters, digits, ``_.+=,@-``, not starting with a dot,
    no separator); otherwise a one-line :class:`ParameterError`.  For names taken from data.

    Examples
    --------
    >>> safe_name("job-0001")
    'job-0001'
    >>> safe_name("../../x", "job id")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: job id '../../x' is not a safe file name (letters, digits and _.+=,@- only)
    """
    if not isinstance(name, str) or not _SAFE_NAME.match(name) or name.endswith("."):
        raise ParameterError(f"{what} {name!r} is not a safe file name (letters, digits and _.+=,@- only)")
    return name


def confined(folder: PathLike, relative: Any, what: str = "path") -> Path:
    """``folder / relative`` when ``relative`` is a relative path of safe names that stays inside
    ``folder`` (no ``..``, no absolute path, no symbolic link on the way); else a :class:`ParameterError`.

    Examples
    --------
    >>> confined("results", "jobs/j1.json").as_posix()
    'results/jobs/j1.json'
    >>> confined("results", "/etc/passwd", "result_path")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: result_path '/etc/passwd' is not a relative path inside the folder
    """
    if not isinstance(relative, (str, os.PathLike)) or not str(relative) or os.path.isabs(relative):
        raise ParameterError(f"{what} {str(relative)!r} is not a relative path inside the folder")
    parts = Path(relative).parts
    for part in parts:
        if part in ("..", ".") or not _SAFE_NAME.match(part):
            raise ParameterError(f"{what} {str(relative)!r} is not a relative path inside the folder")
    root = Path(folder)
    step = root
    for part in parts:
        step = step / part
        if step.is_symlink():
            raise ParameterError(f"{what} {str(relative)!r} goes through a symbolic link; refusing it")
    return root.joinpath(*parts)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _as_path(path: Any, what: str, error: type) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise error(f"{what}: path must be a file name, got {type(path).__name__}")
    return Path(path)


def check_input_file(path: PathLike, what: str = "scene file") -> Path:
    """An existing regular file of reasonable size; otherwise a one-line :class:`SceneError`.

    FIFOs and devices are refused (reading one could block forever).
    """
    p = _as_path(path, what, SceneError)
    try:
        st = p.stat()
    except OSError as e:
        raise SceneError(f"cannot read {what} {str(p)!r}: {e.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise SceneError(f"{what} {str(p)!r} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise SceneError(f"{what} {str(p)!r} is not a regular file")
    if st.st_size > MAX_INPUT_BYTES:
        raise SceneError(f"{what} {str(p)!r} is {st.st_size / 1e9:.1f} GB: too large")
    return p


def read_json(path: PathLike, what: str = "scene file") -> Any:
    """Parse a JSON file; every failure is a one-line :class:`~ebcage.errors.SceneError`."""
    p = check_input_file(path, what)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise SceneError(f"cannot read {what} {str(p)!r}: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise SceneError(f"{p.name}: not a UTF-8 text file (byte {e.start})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise SceneError(f"{p.name}: invalid JSON at line {e.lineno} column {e.colno}: {e.msg}") from None
    except RecursionError:
        raise SceneError(f"{p.name}: JSON nested too deeply") from None


def check_output_path(path: PathLike, what: str = "output", inputs: Iterable[PathLike] = (),
                      suffixes: Optional[Sequence[str]] = None) -> Path:
    """Check, before any work, that ``path`` can be written; returns the path to write.

    Parameters
    ----------
    path : str or Path
    what : str
        How the user named it, for the message (``"--out"``).
    inputs : iterable of paths
        Files the run reads: writing over one of them is refused.
    suffixes : sequence of str, optional
        Accepted file name endings (lower case, with the dot).

    Raises
    ------
    ParameterError
        A directory, device or FIFO at the path, an input file, a suffix not accepted, or a
        folder that cannot be created or written.
    """
    p = _as_path(path, what, ParameterError)
    if str(path) == "":
        raise ParameterError(f"{what}: empty file name")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise ParameterError(f"{what}: {str(p)!r} has an unsupported format {p.suffix or '(none)'!r}; "
                             f"use one of {', '.join(suffixes)}")
    why = lookup_error(p)
    if why is not None:
        raise ParameterError(f"{what}: cannot write {str(p)!r}: {why}")
    target = Path(os.path.realpath(p))
    if exists(target):
        st = target.stat()
        if stat.S_ISDIR(st.st_mode):
            raise ParameterError(f"{what}: {str(p)!r} is a directory, not a file")
        if not stat.S_ISREG(st.st_mode):
            raise ParameterError(f"{what}: {str(p)!r} exists and is not a regular file; refusing to replace it")
        if _is_input(target, inputs):
            raise ParameterError(f"{what}: {str(p)!r} is an input of this run; refusing to overwrite it")
    ancestor = target.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ParameterError(f"{what}: cannot create {str(p)!r}: {str(ancestor)!r} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        why = "a read-only file system" if _read_only(ancestor) else "permission denied"
        raise ParameterError(f"{what}: cannot write {str(p)!r}: {why} in {str(ancestor)!r}")
    return target


def _read_only(folder: Path) -> bool:
    """``folder`` is on a file system mounted read-only."""
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):  # pragma: no cover - no statvfs
        return False


def _remove_stale_temps(folder: Path, name: str) -> None:
    """Temporary files of ours for ``name`` whose writing process is gone."""
    for tmp in folder.glob(f".{name}.*{_TEMP_MARK}*"):
        try:
            pid = int(tmp.name[len(name) + 2:].split(".", 1)[0])
        except ValueError:
            continue
        if pid == os.getpid():
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            try:
                tmp.unlink()
            except OSError:
                pass
        except OSError:
            pass  # alive (another user's process): leave it


def write_bytes_atomic(path: PathLike, data: bytes, follow_links: bool = True) -> None:
    """Write ``data`` to ``path`` atomically (see the module docstring).

    With ``follow_links=False`` (files of a folder the run owns: a batch's results, a report's
    job pages) a symbolic link at ``path`` is refused instead of followed.

    Raises
    ------
    ParameterError
        If the path cannot be written (see :func:`check_output_path`).
    """
    if not follow_links and os.path.islink(path):
        raise ParameterError(f"{str(path)!r} is a symbolic link; refusing to write through it")
    target = check_output_path(path)
    folder = target.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ParameterError(f"cannot create folder {str(folder)!r}: {e.strerror}") from None
    _remove_stale_temps(folder, target.name)
    mode = stat.S_IMODE(target.stat().st_mode) if target.exists() else 0o666 & ~_umask()
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}{_TEMP_MARK}", dir=folder)
    except OSError as e:
        raise ParameterError(f"cannot write {str(path)!r}: {e.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fchmod(f.fileno(), mode)
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):  # a full disk, a quota, a folder made read-only meanwhile
            kept = "the file there is unchanged" if target.exists() else "nothing written"
            raise ParameterError(f"cannot write {str(path)!r}: {e.strerror or e}; {kept}") from None
        raise
    try:  # make the rename itself durable
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def write_text_atomic(path: PathLike, text: str, follow_links: bool = True) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode("utf-8"), follow_links)


def json_text(data: Any, path: Optional[PathLike] = None, indent: int = 1) -> str:
    """``data`` as JSON text; with ``path``, also written there atomically (with a final newline),
    its source files recorded relative to the written file (:func:`portable_sources`).
    """
    if path is not None:
        data = portable_sources(data, _as_path(path, "path", ParameterError))
    text = json.dumps(data, indent=indent)
    if path is not None:
        write_text_atomic(path, text + "\n")
    return text


def _map_source_files(data: Any, change: Callable[[str], Dict[str, Any]], inside: bool = False) -> Any:
    """A copy of ``data`` in which every ``"file"`` string under a ``"source"`` key (the record of
    where imported geometry came from) is replaced by the entries ``change`` gives for it.
    """
    if isinstance(data, dict):
        out: Dict[str, Any] = {}
        for k, v in data.items():
            if inside and k == "file" and isinstance(v, str):
                out.update(change(v))
            else:
                out[k] = _map_source_files(v, change, inside or k == "source")
        return out
    if isinstance(data, list):
        return [_map_source_files(v, change, inside) for v in data]
    return data


def file_digest(path: PathLike) -> Optional[str]:
    """The SHA-256 of a regular file's content (hex), or None where it is no readable regular file."""
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return None
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        return h.hexdigest()
    except OSError:
        return None


def portable_sources(data: Any, out: PathLike) -> Any:
    """``data`` with its source files written as paths relative to the folder of ``out`` (POSIX
    separators) and each with the ``sha256`` of its content, so that a scene or result file and the
    files it came from can move together to another machine.  Relative source paths are read as
    relative to the working directory (where the run found them).
    """
    folder = Path(out).absolute().parent

    def change(file: str) -> Dict[str, Any]:
        absolute = Path(os.path.abspath(file))
        entry: Dict[str, Any] = {"file": Path(os.path.relpath(absolute, folder)).as_posix()}
        digest = file_digest(absolute)
        if digest is not None:
            entry["sha256"] = digest
        return entry

    return _map_source_files(data, change)


def located_sources(data: Any, read_from: PathLike) -> Any:
    """The inverse of :func:`portable_sources` on reading: the source files of data read from the file
    ``read_from`` as paths usable from the working directory (absolute where they were relative).
    """
    folder = Path(read_from).absolute().parent

    def change(file: str) -> Dict[str, Any]:
        return {"file": file if os.path.isabs(file) else os.path.normpath(folder / file)}

    return _map_source_files(data, change)
