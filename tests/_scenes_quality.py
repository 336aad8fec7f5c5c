"""Scenes of the kinds the quality benchmark and tests use (issue 12), with reference escape
levels where they are known.

Each builder returns ``(scene, level)``: ``level(pose)`` is the potential of an explicit
escape path from ``pose`` (so ``level(pose) - P(pose)`` is an upper bound on u*, exact for the
cup and the comb at theta = 0), or ``None`` where no closed form is known (the escape-path
search then gives the reference).
"""
from __future__ import annotations

from typing import Callable, Dict, Optional, Tuple

import numpy as np

from ebcage.geometry import rectangle, regular_polygon
from ebcage.library.scenes import cup_scene, v_block
from ebcage.scene import Potential, Scene

Level = Optional[Callable[[np.ndarray], float]]


def cup() -> Tuple[Scene, Level]:
    """The built-in cup: a 32-gon disk in a U cup; exact level m g (H + r_in)."""
    s = cup_scene()
    r_in = 0.05 * np.cos(np.pi / 32)
    return s, lambda q: s.mass * 9.81 * (0.06 + r_in)


def fingers_palm(radius: float = 0.02, gap: float = 0.024, sides: int = 48) -> Tuple[Scene, Level]:
    """A small disk pushed onto two small square fingertips, far (0.2 m) from a large palm.

    P = F y (push direction +y, F = 1): the disk rests on the fingertips' inner corners.
    From any free pose with y > -0.01 the straight path up to y = r_o (circumradius),
    a turn there and a slide sideways is free, so level = F r_o.
    """
    disk = regular_polygon(sides, radius)
    c, w, h = gap / 2, 0.01, 0.03
    grip = (rectangle(-c - w, -h, -c, 0.0), rectangle(c, -h, c + w, 0.0),
            rectangle(-0.15, -0.22, 0.15, -0.20))
    s = Scene(polygon=disk, gripper=grip, potential=Potential("push", direction=(0.0, 1.0), force=1.0),
              name="fingers-palm")
    return s, lambda q: radius if q[1] > -0.01 else None


def comb(teeth: int = 4, tooth: float = 0.008, depth: float = 0.02, clearance: float = 0.0002
         ) -> Tuple[Scene, Level]:
    """A comb-shaped part (teeth down) interleaved with a comb gripper (teeth up), gravity.

    The part's teeth rest on the gripper's base; to leave it must rise by ``depth`` (its
    teeth clear the gripper's), level = m g (y_rest + depth) along the straight path up.
    """
    pitch = 2 * tooth + 2 * clearance
    n = teeth + 1
    xs = (np.arange(n) - (n - 1) / 2) * pitch                  # gripper teeth centres
    half = (n - 1) / 2 * pitch + tooth / 2 + 0.01
    grip = [rectangle(-half, -0.01, half, 0.0)]
    grip += [rectangle(x - tooth / 2, 0.0, x + tooth / 2, depth) for x in xs]
    px = xs[:-1] + pitch / 2                                   # part teeth centres
    top0, top1 = depth + 0.004, depth + 0.010                  # the part's bar
    left, right = px[0] - tooth / 2, px[-1] + tooth / 2
    outline = [[left, top1], [left, 0.0]]
    for i, x in enumerate(px):
        a, b = x - tooth / 2, x + tooth / 2
        if i > 0:
            outline += [[a, top0], [a, 0.0]]
        outline += [[b, 0.0]]
        if i < len(px) - 1:
            outline += [[b, top0]]
    outline += [[right, top1]]
    part = np.array(outline[::-1], float)
    s = Scene(polygon=part, gripper=tuple(grip), potential=Potential("gravity"), name="comb")
    y_rest = s.centroid[1]
    return s, lambda q: s.mass * 9.81 * (y_rest + depth)


def slot_bar(length: float = 0.08, width: float = 0.01, extra: float = 0.0006) -> Tuple[Scene, Level]:
    """A bar lying in a closed box whose floor has a slot ``extra`` wider than the bar: the
    only way out is to stand up and drop through the slot (gravity).  No closed form.
    """
    bar = rectangle(-length / 2, 0.0, length / 2, width)
    s_half, W, H, t = (width + extra) / 2, 0.07, 0.10, 0.01
    grip = (rectangle(-W - t, -t, -s_half, 0.0), rectangle(s_half, -t, W + t, 0.0),
            rectangle(-W - t, 0.0, -W, H), rectangle(W, 0.0, W + t, H), rectangle(-W - t, H, W + t, H + t))
    s = Scene(polygon=bar, gripper=grip, potential=Potential("gravity"), name="slot-bar")
    return s, None


def t_rotated_slot(angle_deg: float = 45.0, clearance: float = 0.0003) -> Tuple[Scene, Level]:
    """A T whose stem sits in a slot inclined ``angle_deg`` from the vertical, gravity.

    The slot's mouth is the blocks' top face, perpendicular to the slot; the stem (length
    0.04) must be drawn out along the slot: level = potential when the stem's tip reaches
    the mouth moving along the slot axis (an upper bound: near the end it could pivot out).
    """
    stem_w, stem_l, bar_w, bar_t, ins = 0.01, 0.04, 0.05, 0.01, 0.03
    # T in its own frame: stem along -y from the bar
    T = np.array([[-bar_w / 2, 0.0], [-stem_w / 2, 0.0], [-stem_w / 2, -stem_l], [stem_w / 2, -stem_l],
                  [stem_w / 2, 0.0], [bar_w / 2, 0.0], [bar_w / 2, bar_t], [-bar_w / 2, bar_t]])[::-1]
    a = np.radians(angle_deg)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    # slot in the T frame: |x| < stem_w / 2 + clearance, y < -(stem_l - ins) (the mouth)
    mouth = -(stem_l - ins)
    g = stem_w / 2 + clearance
    blocks = [np.array([[-0.06, mouth], [-g, mouth], [-g, -0.07], [-0.06, -0.07]]),
              np.array([[g, mouth], [0.06, mouth], [0.06, -0.07], [g, -0.07]])]
    blocks.append(np.array([[-0.06, -0.07], [0.06, -0.07], [0.06, -0.08], [-0.06, -0.08]]))
    part = T @ R.T
    def turns_right(b: np.ndarray) -> bool:
        (ax, ay), (bx, by) = b[1:3] - b[0:2]
        return ax * by - ay * bx < 0
    grip = tuple((b @ R.T)[::-1] if turns_right(b) else b @ R.T for b in blocks)
    s = Scene(polygon=part, gripper=grip, potential=Potential("gravity"), name="t-slot")
    axis = R @ np.array([0.0, 1.0])          # out of the slot
    mouth_point = R @ np.array([0.0, mouth])

    def level(q: np.ndarray) -> float:
        # the stem's tip (the part's lowest point along the axis) must reach the mouth
        travel = max(0.0, -float(((s.object_at(q) - mouth_point) @ axis).min()))
        return s.mass * 9.81 * (q[1] + travel * axis[1])
    return s, level


def v_nested(sides: int = 16, radius: float = 0.012) -> Tuple[Scene, Level]:
    """A small disk in a V (half angle 35 degrees) with a ledge and lip on its left arm: a
    secondary cage (the ledge's pocket) inside the primary one (the V), gravity.
    """
    arms = [np.array(p) for p in v_block(np.radians(35.0), 0.15, 0.01)]
    d = np.array([-np.sin(np.radians(35.0)), np.cos(np.radians(35.0))])
    y0 = 0.07
    xa = (y0 / d[1]) * d[0]                    # the left arm's inner face at height y0
    ledge = rectangle(xa - 0.005, y0 - 0.004, xa + 0.035, y0)
    lip = rectangle(xa + 0.031, y0, xa + 0.035, y0 + 0.006)
    s = Scene(polygon=regular_polygon(sides, radius), gripper=(*arms, ledge, lip),
              potential=Potential("gravity"), name="v-nested")
    return s, None


def needle_trough(length: float = 0.2, width: float = 0.003, inner: float = 0.21, wall: float = 0.015,
                  t: float = 0.01) -> Tuple[Scene, Level]:
    """A 200 x 3 mm needle lying in a trough 210 mm wide with 15 mm walls (gravity; issue 24):
    the free space at its rest is a thin sliver in (x, theta).  From any free pose inside the
    trough it escapes by rising straight up (its extent along x does not change) until its
    lowest point clears the walls, then sliding out over them: u* = m g 0.015 from the rest."""
    grip = (rectangle(-inner / 2 - t, -t, inner / 2 + t, 0.0), rectangle(-inner / 2 - t, 0.0, -inner / 2, wall),
            rectangle(inner / 2, 0.0, inner / 2 + t, wall))
    s = Scene(polygon=rectangle(-length / 2, 0.0, length / 2, width), gripper=grip,
              potential=Potential("gravity"), name="needle-trough")
    def level(q: np.ndarray) -> Optional[float]:
        at = s.object_at(q)
        inside = at[:, 0].min() > -inner / 2 and at[:, 0].max() < inner / 2 and at[:, 1].min() >= 0.0
        if not inside and at[:, 1].min() < wall:
            return None
        return s.mass * 9.81 * (q[1] + max(0.0, wall - at[:, 1].min()))
    return s, level


def comb_push(slope: float = 0.4) -> Tuple[Scene, Level]:
    """The comb in a comb pushed obliquely (direction (slope, 1), F = 1; issue 24).  With its
    teeth upright (theta = 0) it escapes straight up until they clear the gripper's, then
    sideways against the push's x part: level F v . (x, max(y, y_rest + depth)) (the straight
    path up of the gravity comb's level)."""
    s, _ = comb()
    d = np.array([slope, 1.0]) / np.hypot(slope, 1.0)
    s = s.with_potential(Potential("push", direction=tuple(d), force=1.0))
    top = s.centroid[1] + 0.02

    return s, lambda q: float(d[0] * q[0] + d[1] * max(q[1], top))


def tight_box(a: float = 0.04, b: float = 0.02, clearance: float = 0.00002, t: float = 0.01
              ) -> Tuple[Scene, Level]:
    """A 40 x 20 mm rectangle in a closed box 0.02 mm larger on every side: a complete cage whose
    rotation is bounded to a fraction of a degree (issue 24)."""
    A, B = a / 2 + clearance, b / 2 + clearance
    grip = (rectangle(-A - t, -B - t, A + t, -B), rectangle(-A - t, B, A + t, B + t),
            rectangle(-A - t, -B, -A, B), rectangle(A, -B, A + t, B))
    return Scene(polygon=rectangle(-a / 2, -b / 2, a / 2, b / 2), gripper=grip, potential=Potential("gravity"),
                 name="tight-box"), None


def needle_slot() -> Tuple[Scene, Level]:
    """A 100 x 1 mm needle in the slot-bar's box whose floor slot is 1.02 mm wide (issue 24):
    u* in [0.475, 0.486] J from its rest."""
    s, _ = slot_bar(length=0.1, width=0.001, extra=0.00002)
    return Scene(s.polygon, s.gripper, s.potential, s.mass, "needle-slot"), None


def _sawtooth_line(teeth: int, pitch: float, depth: float, x0: float) -> np.ndarray:
    """Left to right: each tooth rises ``depth`` over ``pitch`` and drops back vertically."""
    xs = x0 + pitch * np.arange(teeth + 1)
    return np.column_stack([np.repeat(xs, 2)[1:-1], np.tile([0.0, depth], teeth)])


def sawtooth(teeth: int = 24, pitch: float = 0.004, depth: float = 0.003, clearance: float = 0.0002,
             wall: float = 0.008) -> Tuple[Scene, Level]:
    """A bar with a sawtooth underside (``2 teeth + 2`` vertices) resting, interlocked, on a cup
    floor carrying the same teeth ``clearance`` lower, between walls ``wall`` above the teeth
    (issue 24's interlocking kind).  No closed form."""
    length = teeth * pitch
    x0 = -length / 2
    line = _sawtooth_line(teeth, pitch, depth, x0)
    part = np.vstack([line, [[x0 + length, depth + 0.006], [x0, depth + 0.006]]])
    w = length / 2 + 0.002
    floor = np.vstack([[[-w, -clearance]], line - [0.0, clearance], [[w, -clearance], [w, -0.01], [-w, -0.01]]])
    grip = (floor[::-1], rectangle(-w - 0.01, -0.01, -w, depth + wall), rectangle(w, -0.01, w + 0.01, depth + wall))
    return Scene(polygon=part, gripper=grip, potential=Potential("gravity"), name="sawtooth"), None


def screw(teeth: int = 24, r_in: float = 0.03, r_out: float = 0.036, depth: float = 0.002, span: float = 2.0,
          clearance: float = 0.0002) -> Tuple[Scene, Level]:
    """A screw-like arc part: an annular sector over ``span`` radians whose outer rim carries
    ``teeth`` threads, lying in a bowl whose inner rim carries the same threads ``clearance``
    farther out (issue 24's interlocking kind).  No closed form."""
    a = np.linspace(-span / 2, span / 2, teeth + 1) - np.pi / 2
    mid = 0.5 * (a[:-1] + a[1:])

    def rim(r: float) -> np.ndarray:            # threads: r at the roots, r + depth at the crests
        t = np.empty(2 * teeth + 1)
        t[0::2], t[1::2] = a, mid
        rr = np.where(np.arange(len(t)) % 2 == 1, r + depth, r)
        return np.column_stack([rr * np.cos(t), rr * np.sin(t)])
    inner = np.column_stack([r_in * np.cos(a[::-2]), r_in * np.sin(a[::-2])])
    part = np.vstack([rim(r_out), inner])
    ext = span / 2 + 0.3                         # the bowl reaches 0.3 rad beyond the part
    edge = r_out + clearance
    back = r_out + depth + 0.01
    b = np.linspace(-np.pi / 2 + ext, -np.pi / 2 - ext, 24)
    bowl = np.vstack([[[edge * np.cos(-np.pi / 2 - ext), edge * np.sin(-np.pi / 2 - ext)]], rim(edge),
                      [[edge * np.cos(-np.pi / 2 + ext), edge * np.sin(-np.pi / 2 + ext)]],
                      np.column_stack([back * np.cos(b), back * np.sin(b)])])
    return Scene(polygon=part, gripper=(bowl,), potential=Potential("gravity"), name="screw"), None


BUILDERS: Dict[str, Callable[[], Tuple[Scene, Level]]] = {
    "cup": cup, "fingers-palm": fingers_palm, "comb": comb, "slot-bar": slot_bar,
    "t-slot": t_rotated_slot, "v-nested": v_nested, "needle-trough": needle_trough, "comb-push": comb_push,
    "tight-box": tight_box, "needle-slot": needle_slot,
    "sawtooth": sawtooth, "screw": screw}
