"""A griffe extension for the API reference (mkdocs.yml): the docstrings' Sphinx roles
(:func:`synthesize`, :class:`~ebcage.scene.Scene`, ...) become links to the objects they name, so
that the docstrings stay readable in ``help()`` and link in the site.

A name is looked up as written (``ebcage.x.y``), then relative to the object whose docstring
holds it, to that object's parents, and to the package; a name found nowhere (a third-party
object) is left as code.
"""

from __future__ import annotations

import re
from typing import Any, Iterator, Optional

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|mod|data|obj|exc):`(~?)([\w.]+)(?:\(\))?`")


def _lookup(root: Any, path: str) -> Optional[str]:
    """The full path of ``path`` inside the package ``root``, if it names an object that the API
    reference shows (public, documented, exported where its module has ``__all__``)."""
    if path == root.path:
        return path
    if not path.startswith(root.path + "."):
        return None
    parts = path[len(root.path) + 1:].split(".")
    if any(p.startswith("_") for p in parts) or parts[0] in ("cli", "examples"):
        return None
    try:
        obj = root[".".join(parts)]
        parent = obj.parent
        exports = parent.exports if parent is not None and parent.is_module else None
        if exports is not None and obj.name not in exports:
            return None
        target = obj.final_target if obj.is_alias else obj
    except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
    return path if target.docstring is not None and target.docstring.value.strip() else None


def _objects(obj: Any) -> Iterator[Any]:
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _objects(member)


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles into cross-references once the whole package is loaded."""

    def on_package(self, *, pkg: Any, **kwargs: Any) -> None:
        for obj in _objects(pkg):
            if obj.docstring is not None:
                obj.docstring.value = ROLE.sub(lambda m: self._link(pkg, obj, m), obj.docstring.value)

    @staticmethod
    def _link(pkg: Any, obj: Any, m: "re.Match[str]") -> str:
        short, name = m.group(1), m.group(2)
        text = name.rsplit(".", 1)[-1] if short else name
        scopes, scope = [], obj
        while scope is not None:
            scopes.append(scope.path)
            scope = scope.parent
        for candidate in [name] + [f"{s}.{name}" for s in scopes]:
            found = _lookup(pkg, candidate)
            if found:
                return f"[`{text}`][{found}]"
        return f"`{text}`"
