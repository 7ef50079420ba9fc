"""analysis tests: the helper module ``analysis_testkit`` is on the path (``pythonpath`` in
pyproject.toml)."""
