"""Provenance: the git revision is gearcosim's checkout's, never that of a repository an installed
package happens to sit in."""

from __future__ import annotations

import subprocess
from pathlib import Path

from gearcosim.run.provenance import REPO_ROOT, git_revision


def _repo(path: Path) -> str:
    path.mkdir(parents=True, exist_ok=True)
    run = lambda *a: subprocess.run(["git", "-C", str(path), *a], check=True, capture_output=True, text=True)  # noqa: E731
    run("init", "-q")
    (path / "f").write_text("x")
    run("add", "f")
    run("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    return run("rev-parse", "HEAD").stdout.strip()


def test_the_checkout_records_its_revision():
    git = git_revision()
    assert git == git_revision(REPO_ROOT)
    if (REPO_ROOT / ".git").exists():  # a clean clone in CI, a work tree here
        assert len(git["revision"]) == 40 and isinstance(git["dirty"], bool)


def test_an_installed_package_inside_another_repository_records_no_revision(tmp_path):
    _repo(tmp_path / "project")
    site = tmp_path / "project" / ".venv" / "lib" / "site-packages"  # the folder above gearcosim/
    (site / "gearcosim").mkdir(parents=True)
    assert git_revision(site) == {"revision": None, "dirty": None}
    (site / "orchestrator").mkdir()  # even with the checkout's layout: not the top of a work tree
    assert git_revision(site) == {"revision": None, "dirty": None}


def test_a_checkout_of_its_own_records_its_revision_and_changes(tmp_path):
    root = tmp_path / "gearcosim"
    rev = _repo(root)
    (root / "orchestrator").mkdir()
    assert git_revision(root) == {"revision": rev, "dirty": False}
    (root / "f").write_text("changed")
    assert git_revision(root) == {"revision": rev, "dirty": True}
    assert git_revision(tmp_path / "nowhere") == {"revision": None, "dirty": None}
