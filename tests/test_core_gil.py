"""The long calls of the compiled core release the GIL: another Python thread keeps running
while they work.  A counter thread records a time stamp every millisecond; a call that held
the GIL would leave no stamp in the middle of its run (the counter thread could only run
just before it started and just after it returned).
"""

import threading
import time

import numpy as np
import pytest

from ebcage import _core
from ebcage.synthesis.lifting import lift

MIN_SECONDS = 0.15   # long enough that the middle of the call is far from its ends
EDGE = 0.03          # the counter thread may run this long right before and after the call


def stamps_during(call):
    """(start, end, stamps of the counter thread) around one call in this thread."""
    stamps, done = [], threading.Event()

    def count():
        last = 0.0
        while not done.is_set():
            now = time.perf_counter()
            if now - last > 1e-3:
                stamps.append(now)
                last = now

    t = threading.Thread(target=count)
    t.start()
    while not stamps:  # the counter runs
        pass
    start = time.perf_counter()
    call()
    end = time.perf_counter()
    done.set()
    t.join()
    return start, end, stamps


def _middle_stamps(make_call, scale, grow, attempts):
    """Grow the input until the call lasts MIN_SECONDS, then yield, per run of it, whether the
    counter thread left a stamp in the middle of the run."""
    for _ in range(8 if grow else 1):
        call = make_call(scale)
        start, end, stamps = stamps_during(call)
        if end - start >= MIN_SECONDS:
            break
        scale *= 2
    else:
        pytest.fail("could not make the call last long enough")
    for attempt in range(attempts):
        if attempt:
            start, end, stamps = stamps_during(call)
        margin = max(EDGE, (end - start) / 4)
        yield any(start + margin < s < end - margin for s in stamps)


# On a loaded machine one run can mislead either way: the OS may leave the counter thread
# unscheduled through a whole call that released the GIL, or keep the calling thread waiting
# for the GIL past `start` while the counter runs.  A few runs settle it; a call that held the
# GIL never leaves a middle stamp, so `runs_concurrently` still fails on it every time.
def runs_concurrently(make_call, scale=1, grow=True, attempts=3):
    """Whether the counter thread ran in the middle of some run of the call."""
    return any(_middle_stamps(make_call, scale, grow, attempts))


def holds_the_gil(make_call, scale=1, grow=True, attempts=3):
    """Whether some run of the call left the counter thread no stamp in its middle."""
    return not all(_middle_stamps(make_call, scale, grow, attempts))


def random_points(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(0, 1, (n, 3)), rng.uniform(0, 1e-4, n)


def random_faces(n_points, m, seed=0):
    rng = np.random.default_rng(seed)
    return np.ascontiguousarray(rng.integers(0, n_points, (m, 4)), dtype=np.int32)


def star(n):
    """A simple, very non-convex polygon with n spikes (hard for the optimal partition)."""
    t = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    r = np.where(np.arange(2 * n) % 2 == 0, 1.0, 0.4 + 0.1 * np.sin(3 * t))
    return np.ascontiguousarray(np.column_stack([r * np.cos(t), r * np.sin(t)]))


def square_pieces(k, size=0.1, seed=0):
    rng = np.random.default_rng(seed)
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) * size
    xy = np.concatenate([sq + rng.uniform(-1, 1, 2) for _ in range(k)])
    return np.ascontiguousarray(xy), np.arange(0, 4 * k + 1, 4, dtype=np.int64)


def test_regular_complex():
    def make(scale):
        xyz, w = random_points(5000 * scale)
        return lambda: _core.regular_complex(xyz, w, 1)
    assert runs_concurrently(make)


def test_dual_graph_periodic():
    def make(scale):  # more samples until the call lasts long enough on this machine
        rng = np.random.default_rng(1)
        k = 10_000 * scale
        poses = np.column_stack([rng.uniform(-1, 1, k), rng.uniform(-1, 1, k), rng.uniform(0, 2 * np.pi, k)])
        lifted = lift(poses, rng.uniform(0.01, 0.05, k), rho=0.2, lam=1.0, copies=1)
        cx = _core.regular_complex(lifted.points, lifted.weights, 0)
        return lambda: cx.dual_graph_periodic(lifted.points, lifted.weights, lifted.samples,
                                              lifted.copies, lifted.height)
    assert runs_concurrently(make)


def test_triangle_values():
    xyz, w = random_points(1000)

    def make(scale):
        faces = random_faces(1000, 20_000 * scale)
        return lambda: _core.triangle_values_cone(xyz, np.sqrt(w) * 1e3, 1.0, 0.0, -1.0, faces, 6, 1)
    assert runs_concurrently(make)


def test_void_persistence():
    def make(scale):
        rng = np.random.default_rng(0)
        n = 100_000 * scale
        node_value = rng.uniform(0, 1, n)
        edge_node = np.ascontiguousarray(rng.integers(0, n, 3 * n), dtype=np.int32)
        edge_other = np.ascontiguousarray(rng.integers(-1, n, 3 * n), dtype=np.int32)
        edge_value = rng.uniform(0, 1, 3 * n)
        candidate = rng.uniform(0, 1, n)
        return lambda: _core.void_persistence(node_value, edge_node, edge_other, edge_value, candidate)
    assert runs_concurrently(make)


@pytest.mark.parametrize("kernel", ["penetration_depth", "clearance"])
def test_pose_kernels(kernel):
    obj_xy, obj_off = square_pieces(20, seed=1)
    grip_xy, grip_off = square_pieces(20, seed=2)

    def make(scale):
        rng = np.random.default_rng(0)
        poses = np.column_stack([rng.uniform(-1, 1, (20_000 * scale, 2)), rng.uniform(0, 6, 20_000 * scale)])
        fn = getattr(_core, kernel)
        return lambda: fn(obj_xy, obj_off, grip_xy, grip_off, poses, 1)
    assert runs_concurrently(make)


def test_convex_partition():
    def make(scale):
        poly = star(10 * scale)
        return lambda: _core.convex_partition(poly, "optimal")
    assert runs_concurrently(make)


def test_a_call_holding_the_gil_is_detected():
    """The check can fail: catastrophic regex backtracking runs in C with the GIL held."""
    import re
    pattern = re.compile(r"(a|aa)*c")

    def make(scale):
        text = "a" * (24 + scale.bit_length())
        return lambda: pattern.match(text)
    assert holds_the_gil(make)
