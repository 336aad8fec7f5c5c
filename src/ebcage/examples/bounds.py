"""How secure is one grasp?  Certified lower and explicit upper bounds for a pose.

Run: ``python -m ebcage.examples.bounds``; writes ``bounds-example.png``.
"""
import numpy as np

import ebcage


def main() -> None:
    scene = ebcage.library.scenes.load("cup")
    rest = (0.0, 0.05 * np.cos(np.pi / 32), 0.0)  # the disk lying flat on the cup's floor
    a = ebcage.analyze(scene, rest, samples=200_000, seed=0)
    print(a.summary())
    print(f"exact value {9.81 * 0.06:.4f} J lies in [{a.lower:.4f}, {a.upper:.4f}]")
    a.plot("bounds-example.png")
    print("wrote bounds-example.png")


if __name__ == "__main__":
    main()
