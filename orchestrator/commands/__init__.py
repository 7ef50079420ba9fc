"""Subcommands of the ``gearcosim`` command line, one module each (see :mod:`gearcosim.cli`)."""
