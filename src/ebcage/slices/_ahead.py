"""Slice graphs built ahead, on a private overlay of the geometry cache.

A synthesis builds its slices' first graph in a thread while the sampled complex is built, and
may go on to build the refined graphs its cages will probably ask for.  Building a graph adds
witnesses to the cached slabs it shares (:meth:`SliceGraph._exact_witness_pass`), which changes
what any later graph starts from; so a graph built ahead works on an :class:`Overlay` of the
cache: it reads the cache, keeps what it writes, and copies a cached slab before changing it.
Only when the synthesis asks for exactly the graphs built ahead are they adopted
(:func:`adopt`): their writes join the cache as if they had been built then; otherwise they are
dropped, and the cache is as if they had never been built.
"""

from __future__ import annotations

import copy
from typing import Any, Dict, Hashable, List, Optional

import shapely

from ._graph import _WITNESS_LOCK, SliceGraph, _Slab

__all__ = ["Overlay", "on_overlay", "adopt"]


class Overlay(Dict[Any, Any]):
    """A geometry cache's private layer: reads fall through to ``base`` (a slab or a list is
    copied into the layer on its first read, as it may be changed), writes stay here.
    """

    speculative = True

    def __init__(self, base: Dict[Any, Any]):
        super().__init__()
        self.base = base

    def __contains__(self, key: object) -> bool:
        return dict.__contains__(self, key) or key in self.base

    def __getitem__(self, key: Hashable) -> Any:
        if dict.__contains__(self, key):
            return dict.__getitem__(self, key)
        value = self.base[key]
        if isinstance(value, _Slab):
            with _WITNESS_LOCK:
                value = copy.copy(value)
                value.searched = None if value.searched is None else value.searched.copy()
            dict.__setitem__(self, key, value)
        elif isinstance(value, list):
            value = list(value)
            dict.__setitem__(self, key, value)
        return value

    def get(self, key: Hashable, default: Any = None) -> Any:
        return self[key] if key in self else default

    def setdefault(self, key: Hashable, default: Any = None) -> Any:
        if key not in self:
            self[key] = default
        return self[key]


def on_overlay(graph: SliceGraph) -> SliceGraph:
    """A shallow copy of ``graph`` whose refinements are built on a new :class:`Overlay` of its
    cache (the copy itself shares everything else and is only read).
    """
    shadow = copy.copy(graph)
    shadow._cache = Overlay(graph._cache)
    return shadow


def adopt(chain: List[SliceGraph]) -> Optional[List[SliceGraph]]:
    """Make the graphs built on one overlay (in the order built) graphs of its base cache: the
    overlay's writes join the cache, its changed copies of cached slabs are written back into
    them, and the graphs use the cache from now on.  None (and nothing changed) when an exact
    free polygon the overlay computed differs bit for bit from the one the cache got meanwhile
    (the graphs would not be those built now).
    """
    if not chain:
        return chain
    layer = chain[0]._cache
    assert isinstance(layer, Overlay)
    base = layer.base
    for key, value in dict.items(layer):
        if isinstance(key, tuple) and key[:1] == ("exact",) and key in base \
                and shapely.to_wkb(value) != shapely.to_wkb(base[key]):
            return None
    slab_keys = base.setdefault(("slab keys",), [])
    for key, value in dict.items(layer):
        if key == ("slab keys",):
            slab_keys += [k for k in value if k not in slab_keys]
        elif isinstance(value, _Slab) and key in base:
            old = base[key]
            with _WITNESS_LOCK:
                old.witness, old.witness_triangle, old.searched = value.witness, value.witness_triangle, value.searched
        elif key not in base:
            base[key] = value
    for g in chain:
        g._cache = base
        g._slabs = [base[(sl.lo, sl.hi)] for sl in g._slabs]
        g._remember()
    return chain
