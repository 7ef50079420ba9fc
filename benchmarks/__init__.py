"""Performance measurements (not timed tests). Run all with ``python -m benchmarks``.

Each ``bench_*.py`` module has a ``main()`` that times our implementation and its baseline side by side
in one run, prints ratios of medians, and writes ``benchmarks/results/<name>.json``.
"""
