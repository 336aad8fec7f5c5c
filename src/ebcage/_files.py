"""Reading and writing files: atomic writes so that an interrupted run leaves nothing partial."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Union

__all__ = ["write_text_atomic", "write_bytes_atomic", "read_json"]


def read_json(path: Union[str, Path], what: str = "scene file") -> Any:
    """Parse a JSON file; every failure is a one-line :class:`~ebcage.errors.SceneError`."""
    from .errors import SceneError
    p = Path(path)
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


def write_bytes_atomic(path: Union[str, Path], data: bytes) -> None:
    """Write to a temporary file beside ``path`` and rename it into place."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_text_atomic(path: Union[str, Path], text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))
