"""The spec grammar: ``NAME`` or ``NAME:key=value,key=value`` names a gripper, a part or a
potential (a vector value continues over commas: ``push:direction=1,0,force=2``);
:func:`compose_scene` turns three specs into a :class:`~ebcage.scene.Scene`, and
:func:`list_library` / :func:`markdown_table` describe everything the registry holds.

Examples
--------
>>> with_param("parallel-jaw:opening=0.1,finger_length=0.05", "opening", 0.14)
'parallel-jaw:opening=0.14,finger_length=0.05'
>>> with_param("L", "size", 0.09)
'L:size=0.09'
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

from .._checks import check_number, check_number_text, did_you_mean, split_key_values
from ..errors import ParameterError
from ..scene import G, Potential, Scene
from ._params import GRIPPERS, PARTS, SUMMARIES, Generator, Param, Part, Polygons, fmt

__all__ = ["gripper_names", "part_names", "parse_gripper_spec", "parse_part_spec", "parse_potential_spec",
           "push_force", "compose_scene", "list_library", "markdown_table", "with_param", "spec_params"]

Items = List[Tuple[str, List[str]]]


def gripper_names() -> List[str]:
    """Names of the built-in grippers (the keys of :data:`GRIPPERS`)."""
    return list(GRIPPERS)


def part_names() -> List[str]:
    """Names of the built-in parts (the keys of :data:`PARTS`)."""
    return list(PARTS)


def _split_spec(spec: Any, kind: str) -> Tuple[str, Items]:
    """``"name:k=v,k=v1,v2"`` -> ("name", [("k", ["v"]), ("k", ["v1", "v2"])]) (see
    :func:`~ebcage._checks.split_key_values`).
    """
    if not isinstance(spec, str):
        raise ParameterError(f"{kind} spec must be a string, got {type(spec).__name__}")
    name, sep, rest = spec.strip().partition(":")
    name = name.strip()
    if not name:
        raise ParameterError(f"empty {kind} spec {spec!r}: expected NAME or NAME:key=value,...")
    return name, split_key_values(rest, f"{kind} {name!r}", spec) if sep else []


def _registered(name: str, kind: str, registry: Mapping[str, Generator[Any]]) -> Generator[Any]:
    if name not in registry:
        raise ParameterError(f"unknown {kind} {name!r}{did_you_mean(name, registry)}; "
                             f"choose one of: {', '.join(registry)}")
    return registry[name]


def _unknown_parameter(label: str, key: str, known: List[str]) -> ParameterError:
    listed = ", ".join(known) if known else "none (it takes no parameters)"
    return ParameterError(f"{label}: unknown parameter {key!r}{did_you_mean(key, known)}; parameters: {listed}")


def spec_params(spec: str, kind: str) -> Tuple[str, Dict[str, Param]]:
    """The name of a gripper or part spec (``kind``) and its generator's parameters.

    Examples
    --------
    >>> name, params = spec_params("star:points=6", "part")
    >>> name, list(params)
    ('star', ['points', 'outer_radius', 'inner_radius', 'density'])
    """
    name, _ = _split_spec(spec, kind)
    fn = _registered(name, kind, GRIPPERS if kind == "gripper" else PARTS)
    return name, {p.name: p for p in fn.params}


def _call_spec(spec: Any, kind: str, registry: Mapping[str, Generator[Any]]) -> Any:
    name, items = _split_spec(spec, kind)
    fn = _registered(name, kind, registry)
    params = {p.name: p for p in fn.params}
    label = fn.label
    kwargs: Dict[str, float] = {}
    for key, values in items:
        if key not in params:
            raise _unknown_parameter(label, key, list(params))
        if len(values) != 1:
            raise ParameterError(f"{label}: {key} takes one number, got {','.join(values)!r}")
        kwargs[key] = check_number_text(values[0], f"{label}: {key}")
    return fn(**kwargs)


def with_param(spec: str, key: str, value: Union[int, float], kind: str = "gripper") -> str:
    """``spec`` with parameter ``key`` set to ``value`` (replaced if present, else appended).

    A value given for ``key`` must be one number even though it is replaced (as the spec's own
    parse requires): a sweep refuses ``opening=0.1,xyz`` as ``synth`` does.
    """
    name, items = _split_spec(spec, kind)
    for k, values in items:
        if k == key:
            if len(values) != 1:
                raise ParameterError(f"{kind} {name!r}: {key} takes one number, got {','.join(values)!r}")
            check_number_text(values[0], f"{kind} {name!r}: {key}")
    text = format(float(value), ".12g")
    items = [(k, [text] if k == key else v) for k, v in items]
    if not any(k == key for k, _ in items):
        items.append((key, [text]))
    return name + ":" + ",".join(f"{k}={','.join(v)}" for k, v in items)


def parse_gripper_spec(spec: str) -> Polygons:
    """The gripper polygons of a spec ``NAME[:param=value,...]`` (see :func:`list_library`).

    Raises
    ------
    ParameterError
        For an unknown gripper or parameter, a non-numeric value or one out of range; the
        message names the gripper and the parameter.

    Examples
    --------
    >>> len(parse_gripper_spec("parallel-jaw:opening=0.12,finger_length=0.05"))
    3
    >>> parse_gripper_spec("parallel-jaw:opening=-1")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: gripper 'parallel-jaw': opening must be > 0, got -1.0
    """
    return _call_spec(spec, "gripper", GRIPPERS)


def parse_part_spec(spec: str) -> Part:
    """``(polygon centred at its centroid, mass)`` of a part spec ``NAME[:param=value,...]``.

    Examples
    --------
    >>> poly, mass = parse_part_spec("hex")
    >>> len(poly), mass
    (6, 0.9827)
    >>> len(parse_part_spec("L:size=0.08")[0]), len(parse_part_spec("random:seed=3,n=12")[0])
    (6, 12)
    """
    return _call_spec(spec, "part", PARTS)


def push_force(friction: float, object_mass: float, gripper_mass: float = 0.0, g: float = G) -> float:
    """Pushing force F = mu (m_O + m_G) g: :meth:`ebcage.scene.Potential.friction_force`.

    Quasi-static pushing on a horizontal support with Coulomb friction coefficient mu and a
    uniform pressure distribution: the support's friction on the sliding part has magnitude at
    most mu m_O g (exactly that in pure translation; the pressure distribution shapes only its
    moment), and on the gripper, which slides on the same support, at most mu m_G g.  With
    inertia negligible, the force needed to move part and gripper at constant velocity is
    therefore bounded by mu (m_O + m_G) g, and that bound is the F of the push potential
    P = F v.(x, y) (section 2 of Mahler et al., "Energy-bounded caging: formal definition and
    2-D energy lower bound algorithm based on weighted alpha shapes", WAFR 2016 / RA-L 2016).

    Examples
    --------
    >>> round(push_force(0.3, 1.0, 0.5), 6)
    4.4145
    """
    return float(Potential.friction_force(friction, object_mass, gripper_mass, g))


_POTENTIAL_KEYS = {"none": (), "gravity": ("g",),
                   "push": ("direction", "force", "friction", "gripper_mass", "g")}


def parse_potential_spec(spec: str, object_mass: Optional[float] = None) -> Potential:
    """A :class:`~ebcage.scene.Potential` from a spec.

    Forms: ``none``; ``gravity`` or ``gravity:g=9.81``; ``push`` with
    ``direction=vx,vy`` (default ``0,1``, the library's nominal +y; normalised) and either
    ``force=F`` (default 1 N) or ``friction=mu`` with optional ``gripper_mass=m_G`` (default
    0 kg) and ``g`` (default 9.81), which give F = mu (m_O + m_G) g (see :func:`push_force`)
    and need the part's mass ``object_mass``.

    Raises
    ------
    ParameterError
        For an unknown kind or parameter, a bad value, both force and friction, gripper_mass
        without friction, or friction without ``object_mass``.

    Examples
    --------
    >>> p = parse_potential_spec("push:direction=1,0,force=2")
    >>> p.kind, p.direction, p.force
    ('push', (1.0, 0.0), 2.0)
    >>> p = parse_potential_spec("push:direction=0,1,friction=0.3,gripper_mass=0.5", object_mass=1.0)
    >>> round(p.force, 6), p.friction, p.gripper_mass
    (4.4145, 0.3, 0.5)
    >>> parse_potential_spec("gravity:g=9.81").kind, parse_potential_spec("none").kind
    ('gravity', 'none')
    """
    kind, items = _split_spec(spec, "potential")
    if kind not in _POTENTIAL_KEYS:
        raise ParameterError(f"unknown potential {kind!r}{did_you_mean(kind, _POTENTIAL_KEYS)}; "
                             f"choose one of: {', '.join(_POTENTIAL_KEYS)}")
    label = f"potential {kind!r}"
    allowed = _POTENTIAL_KEYS[kind]
    values: Dict[str, List[float]] = {}
    for key, texts in items:
        if key not in allowed:
            raise _unknown_parameter(label, key, list(allowed))
        want = 2 if key == "direction" else 1
        if len(texts) != want:
            raise ParameterError(f"{label}: {key} takes {'two numbers vx,vy' if want == 2 else 'one number'}, "
                                 f"got {','.join(texts)!r}")
        values[key] = [check_number_text(t, f"{label}: {key}") for t in texts]

    def positive(key: str, default: float, strict: bool = True) -> float:
        v = values[key][0] if key in values else default
        if not (v > 0 if strict else v >= 0):
            raise ParameterError(f"{label}: {key} must be {'> 0' if strict else '>= 0'}, got {v:g}")
        return v

    if kind == "none":
        return Potential("none")
    if kind == "gravity":
        return Potential("gravity", g=positive("g", G))
    vx, vy = values.get("direction", [0.0, 1.0])
    norm = math.hypot(vx, vy)
    if norm == 0:
        raise ParameterError(f"{label}: direction must be non-zero, got {vx:g},{vy:g}")
    direction = (vx / norm, vy / norm)
    if "friction" in values:
        if "force" in values:
            raise ParameterError(f"{label}: give either force or friction (with gripper_mass), not both")
        if object_mass is None:
            raise ParameterError(f"{label}: friction needs the part's mass (object_mass) to compute "
                                 "F = friction (m_O + gripper_mass) g")
        m_o = check_number(object_mass, f"{label}: object_mass", positive=True)
        mu = positive("friction", 0.0)
        m_g = positive("gripper_mass", 0.0, strict=False)
        g = positive("g", G)
        return Potential("push", g=g, direction=direction, force=push_force(mu, m_o, m_g, g),
                         friction=mu, gripper_mass=m_g)
    for key in ("gripper_mass", "g"):
        if key in values:
            raise ParameterError(f"{label}: {key} is only used with friction (F = friction (m_O + "
                                 "gripper_mass) g); give friction or drop it")
    return Potential("push", direction=direction, force=positive("force", 1.0))


def compose_scene(object_spec: str, gripper_spec: str, potential_spec: Union[str, Potential],
                  name: Optional[str] = None) -> Scene:
    """A scene from a part spec, a gripper spec and a potential spec (or a Potential).

    The part keeps its centroid at the origin, the gripper frame's nominal grasp point; its
    mass comes from the part (and feeds a friction-based push force).

    Examples
    --------
    >>> s = compose_scene("L:size=0.08", "parallel-jaw", "push:direction=0,1")
    >>> s.name, s.potential.kind, [round(float(v), 12) for v in s.centroid]
    ('L:size=0.08 in parallel-jaw', 'push', [0.0, 0.0])
    """
    polygon, mass = parse_part_spec(object_spec)
    gripper = parse_gripper_spec(gripper_spec)
    if isinstance(potential_spec, Potential):
        potential = potential_spec
    else:
        potential = parse_potential_spec(potential_spec, object_mass=mass)
    if name is None:
        name = f"{object_spec.strip()} in {gripper_spec.strip()}"
    return Scene(polygon=polygon, gripper=gripper, potential=potential, mass=mass, name=name)


def _param_line(p: Param) -> str:
    unit = f" {p.unit}" if p.unit else ""
    return f"      {p.name:<22s} {fmt(p.default) + unit:<16s} {p.limits():<25s} {p.doc}"


def list_library() -> str:
    """A human-readable listing of the grippers (parameters, defaults, ranges), the parts and
    the potential specs, for ``ebcage scenes``.

    Examples
    --------
    >>> text = list_library()
    >>> "parallel-jaw" in text and "opening" in text and "hex" in text
    True
    """
    lines = ["Grippers (NAME[:param=value,...]; lengths in m, angles in degrees; palm at -y, "
             "fingers towards +y):"]
    for name, fn in GRIPPERS.items():
        lines.append(f"  {name:<13s} {SUMMARIES['gripper:' + name]}")
        lines += [_param_line(p) for p in fn.params]
    lines.append("Parts (NAME[:param=value,...]; centred at the area centroid; m, kg):")
    for name, part_fn in PARTS.items():
        lines.append(f"  {name:<13s} {SUMMARIES['part:' + name]}")
        lines += [_param_line(p) for p in part_fn.params]
    lines += ["Potentials:",
              "  none                         no potential: classical caging (complete cages only)",
              "  gravity[:g=9.81]             P = m g y",
              "  push[:direction=vx,vy][,force=F]",
              "                               P = F v.(x, y); default direction 0,1 (+y), force 1 N",
              "  push:direction=vx,vy,friction=mu[,gripper_mass=m_G][,g=9.81]",
              "                               F = mu (m_O + m_G) g (quasi-static pushing, Coulomb friction)"]
    return "\n".join(lines)


def _markdown_params(params: Tuple[Param, ...]) -> str:
    if not params:
        return "none"
    shown = []
    for p in params:
        unit = {"m": " m", "deg": " deg", "": ""}.get(p.unit, f" {p.unit}")
        limits = p.limits()
        shown.append(f"`{p.name}` {fmt(p.default)}{unit}" + ("" if limits == "any" else f" ({limits})"))
    return ", ".join(shown)


def markdown_table() -> str:
    """The docs' tables (docs/how-to/library.md) of the built-in grippers and parts, written from the registry.

    Examples
    --------
    >>> print(markdown_table().splitlines()[2])
    | `parallel-jaw` | parallel jaws: two rectangular fingers on a palm | `opening` 0.12 m (> 0), ...
    """
    lines = ["| gripper | description | parameters: default (range) |", "|---|---|---|"]
    lines += [f"| `{name}` | {SUMMARIES['gripper:' + name]} | {_markdown_params(fn.params)} |"
              for name, fn in GRIPPERS.items()]
    lines += ["", "| part | description | parameters: default (range) |", "|---|---|---|"]
    lines += [f"| `{name}` | {SUMMARIES['part:' + name]} | {_markdown_params(fn.params)} |"
              for name, fn in PARTS.items()]
    return "\n".join(lines) + "\n"
