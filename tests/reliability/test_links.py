"""No path follows a symbolic link the user did not make: the folder lock, ``OUT.partial``, the files
``gearcosim examples`` writes (docs/reliability.md, "Output folders" and "Other commands")."""

from __future__ import annotations

import os

import pytest
from faultkit import QUICKSTART, SHORT, cli, one_line, sets
from gearcosim.run import RunFolderError, claim_run_folder

RUN = ["run", QUICKSTART, "--backend", "inprocess", *sets(SHORT), "--no-progress"]


# -- the folder lock ---------------------------------------------------------------------------------
@pytest.mark.parametrize("dangling", [False, True])
def test_a_symlink_at_the_lock_path_is_refused_and_its_target_left_intact(tmp_path, capsys, dangling):
    victim = tmp_path / "elsewhere" / "precious.txt"
    victim.parent.mkdir()
    if not dangling:
        victim.write_text("precious")
    (tmp_path / ".run.lock").symlink_to(victim)
    code, _, err = cli([*RUN, "--out", tmp_path / "run"], capsys)
    line = one_line(err)
    assert code == 2 and line.startswith("gearcosim run: refused: "), line
    assert f"{tmp_path / '.run.lock'} is a symbolic link" in line and "remove it" in line, line
    if dangling:
        assert not victim.exists()  # O_CREAT through a dangling link would have made it
    else:
        assert victim.read_text() == "precious"
    assert (tmp_path / ".run.lock").is_symlink() and not (tmp_path / "run.partial").exists()


def test_a_lock_path_that_is_a_fifo_or_a_hard_link_is_refused(tmp_path):
    os.mkfifo(tmp_path / ".a.lock")
    with pytest.raises(RunFolderError, match=r"\.a\.lock is not a regular file"):
        claim_run_folder(tmp_path / "a")
    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    os.link(victim, tmp_path / ".b.lock")
    with pytest.raises(RunFolderError, match=r"\.b\.lock is a file with 2 names \(hard links\)"):
        claim_run_folder(tmp_path / "b")
    assert victim.read_text() == "precious"


def test_a_sweep_refuses_a_symlinked_lock_too(tmp_path, capsys):
    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    (tmp_path / ".sweep.lock").symlink_to(victim)
    scen = QUICKSTART.parent / "study_h020.toml"
    code, _, err = cli(["run", scen, "--out", tmp_path / "sweep", "--no-progress"], capsys)
    line = one_line(err)
    assert code == 2 and "is a symbolic link" in line and victim.read_text() == "precious", line
