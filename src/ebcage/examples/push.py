"""Push grasps: a triangle pushed by a V, five push directions within +-45 degrees.

Run: ``python -m ebcage.examples.push``; writes ``push-example.png``.
"""
import ebcage
from ebcage.pushing import push_sweep
from ebcage.results import PushCage


def main() -> None:
    scene = ebcage.library.scenes.load("v-push")
    result = push_sweep(scene, directions=5, samples=200_000, seed=0)
    push_cages = [c for c in result.cages if isinstance(c, PushCage)]  # every cage of a push sweep
    for cage in push_cages[:5]:
        print(f"push angle {cage.angle:+.3f} rad: the part must travel {cage.normalized_energy * 100:.2f} cm "
              f"against the push to escape (pose {cage.pose.round(4).tolist()})")
    print(f"per-direction cost {sum(result.timings['per_direction']) / 5:.3f} s "
          f"after a shared build of {result.timings['build']:.2f} s")
    result.plot("push-example.png")
    print("wrote push-example.png")


if __name__ == "__main__":
    main()
