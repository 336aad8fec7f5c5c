"""Runnable examples: ``python -m ebcage.examples.<name>``.

- ``cup``: synthesise cages of the built-in cup scene and compare with the exact escape energy.
- ``push``: a push-direction sweep for a triangle in a V.
- ``bounds``: two-sided bounds (lower from the complex, upper from an escape path) for one pose.
"""
