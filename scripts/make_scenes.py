"""Regenerate the built-in scene files in src/ebcage/data/scenes from their generators."""
from pathlib import Path

from ebcage.library.scenes import _write_builtins

if __name__ == "__main__":
    _write_builtins(Path(__file__).resolve().parent.parent / "src" / "ebcage" / "data" / "scenes")
