"""Cages of a 32-gon disk in a U cup under gravity, against the exact escape energy m g H.

Run: ``python -m ebcage.examples.cup [samples]``; writes ``cup-example.png``.
"""
import sys

import ebcage


def main(samples: int = 200_000) -> None:
    scene = ebcage.library.scenes.load("cup")
    result = ebcage.synthesize(scene, samples=samples, seed=0)
    print(result.summary())
    u_star = scene.mass * scene.potential.g * 0.06  # the walls are 6 cm high
    if result.best is not None:
        print(f"exact escape energy from rest m g H = {u_star:.4f} J; "
              f"certified {result.best.energy:.4f} J ({result.best.energy / u_star:.0%})")
    result.plot("cup-example.png")
    print("wrote cup-example.png")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200_000)
