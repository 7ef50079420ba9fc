"""Fixtures of the fault-injection suite (helpers in faultkit.py, on the path: ``pythonpath`` in
pyproject.toml): a full disk, a read-only folder."""

from __future__ import annotations

import os
import subprocess

import pytest


@pytest.fixture
def tiny_disk(tmp_path):
    """A 400 kB tmpfs (root and a kernel that lets us mount), else the test is skipped.

    The size-limited-file variant (RLIMIT_FSIZE) runs everywhere (test_disk_full.py)."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(mnt)], capture_output=True)
    if r.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


@pytest.fixture
def read_only_dir(tmp_path):
    """A folder this process cannot write in: a read-only tmpfs as root, mode 0555 otherwise."""
    d = tmp_path / "ro"
    d.mkdir()
    if os.geteuid() == 0:
        r = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(d)], capture_output=True
        )
        if r.returncode:
            pytest.skip(f"root ignores permissions and cannot mount a read-only tmpfs: {r.stderr.decode()}")
        try:
            yield d
        finally:
            subprocess.run(["umount", "-l", str(d)], check=False)
    else:
        d.chmod(0o555)
        try:
            yield d
        finally:
            d.chmod(0o755)
