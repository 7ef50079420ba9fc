"""Provenance of results: versions, platform, git revision and time stamps."""

from __future__ import annotations

import datetime as _dt
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "environment", "git_revision", "now"]

REPO_ROOT = Path(__file__).resolve().parents[2]
PACKAGES = (
    "numpy",
    "scipy",
    "numba",
    "fmpy",
    "pythonfmu",
    "xarray",
    "h5netcdf",
    "h5py",
    "matplotlib",
    "tqdm",
)


def git_revision(root: Path | None = None) -> dict[str, Any]:
    """Git revision of gearcosim's source checkout and whether it has local changes.

    ``root`` (default: the folder above the package) counts only when it is the top of a git work tree
    holding ``orchestrator/`` (gearcosim's checkout layout): an installed package lives in an
    environment that may sit inside some other repository, whose revision says nothing about
    gearcosim; then (and outside any checkout) both are ``None`` and the version identifies the code.
    """
    root = REPO_ROOT if root is None else root
    if not (root / "orchestrator").is_dir():
        return {"revision": None, "dirty": None}
    try:
        top = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--show-toplevel"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        if Path(top).resolve() != root.resolve():
            return {"revision": None, "dirty": None}
        rev = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        return {"revision": rev, "dirty": bool(dirty)}
    except (OSError, subprocess.SubprocessError):
        return {"revision": None, "dirty": None}


def environment() -> dict[str, Any]:
    """Python, platform, package versions and git revision."""
    from importlib.metadata import PackageNotFoundError, version

    versions: dict[str, str | None] = {}
    for name in ("gearcosim", *PACKAGES):
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = None
    return {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "versions": versions,
        "git": git_revision(),
    }


def now() -> str:
    """UTC time stamp (ISO 8601, seconds)."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
