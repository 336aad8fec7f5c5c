"""The package version, in a module of its own so that any module may import it.

The one place the version is written: the build reads it from here (pyproject.toml's
``[tool.scikit-build.metadata.version]``), results and reports record it, and CHANGELOG.md
names what each release changed.  Between releases it is the next release's ``.devN``.
"""

__version__ = "0.6.0.dev0"
