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


@pytest.mark.fmu
def test_a_sweep_refuses_a_symlinked_lock_too(tmp_path, capsys):
    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    (tmp_path / ".sweep.lock").symlink_to(victim)
    scen = QUICKSTART.parent / "study_h020.toml"
    code, _, err = cli(["run", scen, "--out", tmp_path / "sweep", "--no-progress"], capsys)
    line = one_line(err)
    assert code == 2 and "is a symbolic link" in line and victim.read_text() == "precious", line


# -- OUT.partial ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["link to a folder", "dangling link", "file"])
def test_a_partial_that_is_a_link_or_a_file_is_refused_even_with_overwrite(tmp_path, capsys, kind):
    victim = tmp_path / "mine"
    victim.mkdir()
    (victim / "data.txt").write_text("precious")
    partial = tmp_path / "run.partial"
    if kind == "link to a folder":
        partial.symlink_to(victim)
    elif kind == "dangling link":
        partial.symlink_to(tmp_path / "missing")
    else:
        partial.write_text("not a folder")
    shown = "is a symbolic link (to " if "link" in kind else "is not a folder (a file or a special file)"
    for extra in ([], ["--overwrite"]):
        code, _, err = cli([*RUN, "--out", tmp_path / "run", *extra], capsys)
        line = one_line(err)
        assert code == 2 and line.startswith("gearcosim run: refused: "), line
        assert f"{partial} {shown}" in line and "even with --overwrite" in line, line
    assert (victim / "data.txt").read_text() == "precious" and sorted(p.name for p in victim.iterdir()) == [
        "data.txt"
    ]
    assert partial.is_symlink() == ("link" in kind) and not (tmp_path / "missing").exists()
    assert not (tmp_path / "run").exists()


# -- gearcosim examples -------------------------------------------------------------------------------
def test_examples_do_not_write_through_a_dangling_link_in_out(tmp_path, capsys):
    out, outside = tmp_path / "ex", tmp_path / "outside"
    out.mkdir()
    outside.mkdir()
    (out / "quickstart.toml").symlink_to(outside / "planted.toml")
    code, _, err = cli(["examples", "--out", out], capsys)
    line = one_line(err)
    assert code == 2 and f"{out / 'quickstart.toml'} (a symbolic link to " in line and "--force" in line
    assert list(outside.iterdir()) == [] and not (out / "flsfd_swap.toml").exists()  # nothing copied
    code, stdout, _ = cli(["examples", "--out", out, "--force"], capsys)
    assert code == 0 and "overwritten" in stdout
    link = out / "quickstart.toml"
    assert not link.is_symlink() and link.read_text() == QUICKSTART.read_text()
    assert list(outside.iterdir()) == []  # the link was replaced, nothing created outside --out


def test_examples_force_replaces_a_link_not_its_target(tmp_path, capsys):
    out, target = tmp_path / "ex", tmp_path / "mine.toml"
    out.mkdir()
    target.write_text("# my own scenario\n")
    (out / "quickstart.toml").symlink_to(target)
    assert cli(["examples", "--out", out, "--force"], capsys)[0] == 0
    assert target.read_text() == "# my own scenario\n"
    assert not (out / "quickstart.toml").is_symlink()
    assert (out / "quickstart.toml").read_text() == QUICKSTART.read_text()


def test_examples_refuse_a_symlinked_subfolder_even_with_force(tmp_path, capsys):
    out, elsewhere = tmp_path / "ex", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "user_fmus").symlink_to(elsewhere)
    for extra in ([], ["--force"]):
        code, _, err = cli(["examples", "--out", out, *extra], capsys)
        line = one_line(err)
        assert code == 2 and f"{out / 'user_fmus'} is a symbolic link (to {elsewhere})" in line, line
    assert list(elsewhere.iterdir()) == [] and list(out.iterdir()) == [out / "user_fmus"]


def test_examples_into_a_linked_out_folder_the_user_named_are_copied(tmp_path, capsys):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "ex").symlink_to(real)
    assert cli(["examples", "--out", tmp_path / "ex"], capsys)[0] == 0
    assert (real / "quickstart.toml").read_text() == QUICKSTART.read_text()
