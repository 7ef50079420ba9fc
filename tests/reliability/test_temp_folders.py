"""Temporary folders: an FMU that cannot be unpacked (a full disk, a zip bomb) leaves no folder and is
reported under the unit's fmu key; the unpacked FMUs of a process killed during validation are
removed by the next one, those of a live process are kept (docs/reliability.md, "FMUs and their
cache")."""

from __future__ import annotations

import errno
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest
from faultkit import QUICKSTART, cli, one_line
from gearcosim.builtin import builtin_fmu_path
from gearcosim.cosim.tempdirs import OWNER_FILE, remove_stale


@pytest.fixture
def tmpdir_(tmp_path, monkeypatch):
    """This test's own temporary folder (tempfile's and the subprocesses' TMPDIR)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.setenv("TMPDIR", str(tmp))
    return tmp


@pytest.fixture
def user_fmu(tmp_path) -> list[str]:
    """``--set`` arguments making damper_p a user FMU (a copy of the standalone C damper): validation
    initialises it through fmpy, unpacked (the built-in Python units are initialised in this process;
    a C FMU, because a user copy of the Python damper FMU would lend its unpacked ``ersfd`` to the
    built-in damper_g of a fresh process, which then fails once that folder is removed)."""
    fmu = tmp_path / "Damper.fmu"
    shutil.copy(builtin_fmu_path("ersfd_damper_standalone"), fmu)
    return ["--set", f"units.damper_p.fmu='{fmu}'"]


def _gcs(folder: Path) -> list[Path]:
    return [p for p in folder.iterdir() if p.name.startswith("gcs")]


@pytest.mark.fmu
def test_a_failed_unpack_leaves_no_folder_and_names_the_fmu_key(tmpdir_, user_fmu, capsys, monkeypatch):
    """A full disk while unpacking: the issue saw 300 MB left per validate, under the wrong key
    (``units.damper.parameters: ... [Errno 28]``)."""
    import fmpy

    def full_disk(filename, unzipdir=None, include=None):
        (Path(unzipdir) / "binaries").mkdir()
        (Path(unzipdir) / "binaries" / "part").write_bytes(b"\0" * 1000)  # half-way
        raise OSError(errno.ENOSPC, "No space left on device", str(Path(unzipdir) / "binaries" / "big"))

    monkeypatch.setattr(fmpy, "extract", full_disk)
    code, _, err = cli(["validate", QUICKSTART, *user_fmu], capsys)
    line = one_line(err)
    assert code == 2, err
    assert (
        "units.damper_p.fmu: unit 'damper_p': cannot unpack" in line and "No space left on device" in err
    ), err
    assert "the folder is removed" in err and "parameters" not in err, err
    assert _gcs(tmpdir_) == []


@pytest.mark.fmu
def test_a_full_temporary_disk_leaves_no_folder(tiny_disk, user_fmu, capsys, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tiny_disk))
    code, _, err = cli(["validate", QUICKSTART, *user_fmu], capsys)
    line = one_line(err)
    assert code == 2 and "units.damper_p.fmu: unit 'damper_p': cannot unpack" in line, err
    assert "No space left on device" in err and "set TMPDIR to a folder with room" in err, err
    assert _gcs(tiny_disk) == []


@pytest.mark.fmu
def test_an_fmu_that_would_unpack_to_too_much_is_refused(tmpdir_, tmp_path, capsys, monkeypatch):
    import gearcosim.files

    monkeypatch.setattr(gearcosim.files, "MAX_UNPACKED_BYTES", 16 * 2**20)  # the real limit is 1 GiB
    bomb = tmp_path / "Bomb.fmu"
    shutil.copy(builtin_fmu_path("ersfd_damper_standalone"), bomb)
    size = bomb.stat().st_size
    with zipfile.ZipFile(bomb, "a", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("resources/zeros.bin", b"\0" * (32 * 2**20))  # 32 MiB in 32 kB
    assert bomb.stat().st_size - size < 100_000
    code, _, err = cli(["validate", QUICKSTART, "--set", f"units.damper_p.fmu='{bomb}'"], capsys)
    line = one_line(err)
    assert code == 2 and "units.damper_p.fmu: Bomb.fmu would unpack to " in line, line
    assert "the largest resources/zeros.bin 32 MiB" in line and "more than the 16 MiB" in line, line
    assert _gcs(tmpdir_) == []


def test_the_default_unpack_limit_is_1_gib():
    from gearcosim.files import MAX_UNPACKED_BYTES

    assert MAX_UNPACKED_BYTES == 2**30


def _holder(base: Path) -> subprocess.Popen:
    """A process that owns an unpack folder in ``base`` and waits."""
    code = (
        "import sys, time\n"
        "from gearcosim.cosim.tempdirs import OwnedDir\n"
        f"d = OwnedDir('fmu', 'damper_p', base={str(base)!r})\n"
        "print(d.path, flush=True)\n"
        "time.sleep(120)\n"
    )
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)


def test_stale_folders_are_removed_and_live_ones_kept(tmp_path):
    killed, live = _holder(tmp_path), _holder(tmp_path)
    try:
        gone = Path(killed.stdout.readline().strip())
        kept = Path(live.stdout.readline().strip())
        assert gone.name.startswith(f"gcs-fmu-{killed.pid}-damper_p-") and (gone / OWNER_FILE).exists()
        killed.kill()
        killed.wait()
        # a folder named after a dead pid but locked by a live process (another pid namespace) is kept
        other = tmp_path / f"gcs-fmu-{killed.pid}-namespace"
        os.rename(kept, other)
        dead_pid_no_lock = tmp_path / f"gcs-fmu-{killed.pid}-older"
        dead_pid_no_lock.mkdir()
        link = tmp_path / f"gcs-fmu-{killed.pid}-link"
        link.symlink_to(tmp_path / "elsewhere")
        (tmp_path / "elsewhere").mkdir()
        assert sorted(remove_stale(tmp_path)) == sorted([gone, dead_pid_no_lock])
        assert not gone.exists() and other.is_dir()
        assert link.is_symlink() and (tmp_path / "elsewhere").is_dir()
    finally:
        for p in (killed, live):
            p.kill()
            p.wait()
            p.stdout.close()


@pytest.mark.fmu
def test_a_validation_killed_while_unpacking_is_cleaned_up_by_the_next(tmpdir_, user_fmu, capsys):
    """``gcs_*`` folders of a killed validation stayed for ever; now the next run removes them. The
    process kills itself (SIGKILL) right after fmpy unpacked the FMU, inside the validation."""
    code = (
        "import os, signal, sys\n"
        "import fmpy\n"
        "real = fmpy.extract\n"
        "def extract_then_die(*a, **k):\n"
        "    real(*a, **k)\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
        "fmpy.extract = extract_then_die\n"
        "from gearcosim.cli import main\n"
        f"sys.exit(main(['validate', {str(QUICKSTART)!r}, *{user_fmu!r}]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    left = _gcs(tmpdir_)
    assert len(left) == 1 and left[0].name.startswith("gcs-fmu-"), left
    assert left[0].name.split("-")[3] == "damper_p" and (left[0] / "modelDescription.xml").exists()
    code, _, err = cli(["validate", QUICKSTART, *user_fmu], capsys)
    assert code == 0, err
    assert _gcs(tmpdir_) == []
