"""Ctrl-C reaches long C++ stages: SIGINT sent while the core works raises KeyboardInterrupt
within a fraction of a second (the loops poll Python's signal handlers), and the CLI exits
with 130 and a one-line message.
"""

import os
import sys
import textwrap

import pytest

from _processes import interrupt_after

pytestmark = pytest.mark.slow

LATE = 3.0  # CPU seconds from the signal to the exit (load-independent, unlike the clock); includes
           # an uninterruptible spatial sort (~1 s for 1M points) when the signal comes as the
           # triangulation starts, while ignoring the signal would cost the stage's > 5 s of work

# Each stage: setup code, then the call (inputs sized so that it lasts well over 5 s).
STAGES = {
    "triangulation-sequential": (
        "xyz = rng.uniform(0, 1, (1_000_000, 3)); w = rng.uniform(0, 1e-6, len(xyz))",
        "_core.regular_complex(xyz, w, 1)"),
    "triangulation-parallel": (
        "xyz = rng.uniform(0, 1, (1_000_000, 3)); w = rng.uniform(0, 1e-6, len(xyz))",
        "_core.regular_complex(xyz, w, 0)"),
    "cone-values": (
        "xyz = rng.uniform(0, 1, (1000, 3)); reach = np.full(1000, 0.3)\n"
        "faces = np.ascontiguousarray(rng.integers(0, 1000, (20_000_000, 4)), dtype=np.int32)",
        "_core.triangle_values_cone(xyz, reach, 1.0, 0.0, -1.0, faces, 12, 0)"),
    "persistence": (
        "n = 4_000_000; nv = rng.uniform(0, 1, n); ev = rng.uniform(0, 1, 3 * n)\n"
        "en = np.ascontiguousarray(rng.integers(0, n, 3 * n), dtype=np.int32)\n"
        "eo = np.ascontiguousarray(rng.integers(-1, n, 3 * n), dtype=np.int32)",
        "_core.void_persistence(nv, en, eo, ev, nv)"),
}

CHILD = """
import numpy as np
from ebcage import _core
rng = np.random.default_rng(0)
{setup}
try:
    print("start", flush=True)
    {call}
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_core_stage_raises_keyboard_interrupt_promptly(stage):
    setup, call = STAGES[stage]
    code = textwrap.dedent(CHILD).format(setup=setup, call=call)
    rc, late, out, err = interrupt_after([sys.executable, "-c", code], "start")
    assert rc == 0, err
    assert out.split()[-1] == "interrupted", out + err
    assert late < LATE, f"{stage}: used {late:.2f} CPU s after the signal"


def test_synth_exits_130_without_traceback():
    ebcage = os.path.join(os.path.dirname(sys.executable), "ebcage")
    # progress lines on stderr: the triangulation starts right after sampling
    rc, late, _, err = interrupt_after([ebcage, "synth", "cup", "--samples", "200000"], "sampling", "stderr")
    assert rc == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert late < LATE, f"used {late:.2f} CPU s after the signal"
