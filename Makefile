# The README's two commands: `make demo` and `make test`.  Each installs what is missing.
.PHONY: demo test bench docs clean

demo:
	@scripts/bootstrap.sh all
	@.venv/bin/ebcage demo --out demo-output

test:
	@scripts/bootstrap.sh test
	@.venv/bin/ruff check src tests benchmarks
	@.venv/bin/lint-imports --no-cache >/dev/null || .venv/bin/lint-imports --no-cache
	@.venv/bin/python -m mypy
	@$(MAKE) --no-print-directory docs
# bytecode is cached even where the environment says not to (PYTHONDONTWRITEBYTECODE): else every
# test worker re-rewrites every test module and every CLI subprocess recompiles ebcage (~20 % of
# the command-line tests' CPU)
	@PYTHONDONTWRITEBYTECODE= .venv/bin/python -m pytest tests -n auto --dist worksteal --durations=10

bench:
	@scripts/bootstrap.sh bench
	@.venv/bin/python -m benchmarks.run $(ARGS)
	@.venv/bin/python -m benchmarks.quality $(QUALITY_ARGS)

# the documentation site, in strict mode (a warning, a broken link or reference fails it), into site/
docs:
	@scripts/bootstrap.sh docs
	@NO_MKDOCS_2_WARNING=1 .venv/bin/python -m mkdocs build --strict --quiet

clean:
	rm -rf build demo-output .pytest_cache site
