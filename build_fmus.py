"""Build both FMUs: ``python build_fmus.py [--out build/fmus] [--force]``.

Thin entry point over :func:`gearcosim.fmu_build.build_all` (same as ``gearcosim build-fmus``).
"""

from __future__ import annotations

import sys

from gearcosim.commands.build import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
