# Convenience targets; each is one documented command.
.PHONY: test bench bench-smoke bench-reduced

test:
	python3 -m venv .venv && .venv/bin/pip install -q '.[test]' && .venv/bin/pytest -q

bench:
	.venv/bin/python bench/bench.py

bench-smoke:
	.venv/bin/python bench/bench.py --smoke

bench-reduced:
	.venv/bin/python bench/bench_reduced.py
