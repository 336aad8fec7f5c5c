"""Time to the studio's first certified answer and to the complete one, per built-in scene.

Each scene's request is the first in a fresh process (nothing cached), with the studio's
default options (20000 samples, seed 0, 90 slabs, escape paths within 5 s); then the same scene
with the part's pose moved (the run reused: only the pose's bound is recomputed).  Prints a
Markdown table.  Run: ``nice .venv/bin/python benchmarks/studio_latency.py``.
"""

import json
import os
import subprocess
import sys
import time

CHILD = """
import json, sys, time
from ebcage.studio import Engine
from ebcage.library import scenes
name = sys.argv[1]
eng = Engine()
out = {}
for label, extra in (("first", {}), ("pose", None)):
    t0 = time.perf_counter()
    seen = {}
    state = {"scene": name}
    if extra is None:  # the pose moved a little from the best cage's (or the scene's placement)
        best = out["best_pose"]
        state["pose"] = [best[0] + 0.001, best[1] + 0.001, best[2]]
    def emit(m):
        seen.setdefault(m["type"], time.perf_counter() - t0)
        if m["type"] == "scene":
            out.setdefault("best_pose", m["pose"])
        if m["type"] == "complex" and m["cages"]:
            out["best_pose"] = m["cages"][0]["pose"]
    eng.run(state, emit)
    out[label] = seen
print(json.dumps(out))
"""


def main() -> None:
    from ebcage.library import scenes
    rows = []
    for name in scenes.names():
        res = subprocess.run([sys.executable, "-c", CHILD, name], capture_output=True, text=True, check=True)
        t = json.loads(res.stdout.strip().splitlines()[-1])
        f, p = t["first"], t["pose"]
        rows.append(f"| `{name}` | {f['slices']:.2f} | {f['complex']:.2f} | {f['done']:.2f} | "
                    f"{p['pose']:.2f} | {p['complex']:.2f} | {p['done']:.2f} |")
        print(rows[-1], file=sys.stderr, flush=True)
    load = os.getloadavg()[0]
    print("| scene | first certified answer (s) | sampled complex (s) | complete (s) | "
          "pose moved: slices' bound (s) | pose moved: analyze's bound (s) | pose moved: complete (s) |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print(f"\n(measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load average {load:.1f} "
          f"on {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
