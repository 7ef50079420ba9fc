"""The example scenarios shipped with gearcosim: where they are, and copying them (``gearcosim examples``).

The checkout's ``scenarios/`` folder (the quickstart, the FLSFD and user-FMU swaps, the study files
and the user FMUs' sources: ``user_fmus/linear_bearing.py``, the C rotor ``user_fmus/rigid_rotor.c``
with its ``rigid_rotor.xml`` and ``build_rigid_rotor.py``) is package data of an installed
``gearcosim``, in ``gearcosim/builtin/scenarios/``; in a checkout it is read where it is.

Decisions (also in docs/scenarios.md):

- Copied: every ``*.toml``, ``*.csv`` (input tables) and ``user_fmus/*.py``, ``*.c``, ``*.xml`` of the
  folder (nothing built or run there, such as ``.fmu`` files or results). The relative layout is kept,
  so relative paths in the files (``../build/user_fmus/LinearBearing.fmu``) mean the same in the copy.
- A file already in the target folder with the same content is left as it is; one with other content
  (a user's edit) is never overwritten unless ``force`` is given, and then nothing is copied before
  all such files are named.
- No symbolic link inside the target folder is followed: a link where an example file goes counts
  as a file with other content (kept unless ``force``; then the link itself is replaced by the file,
  the file it points to is not touched, and a dangling link creates nothing outside the folder); a
  link where a subfolder goes (``user_fmus``) is refused. The target folder itself may be a link
  (the user named it).
"""

from __future__ import annotations

import os
import shutil
from functools import partial
from pathlib import Path

from gearcosim.files import write_atomic

__all__ = [
    "EXAMPLES_DIR",
    "EXAMPLE_PATTERNS",
    "ExamplesExist",
    "copy_examples",
    "example_files",
    "locate_examples",
]

_HERE = Path(__file__).resolve().parent

#: The example files, as globs relative to the examples folder (the same as the package data).
EXAMPLE_PATTERNS = ("*.toml", "*.csv", "user_fmus/*.py", "user_fmus/*.c", "user_fmus/*.xml")


class ExamplesExist(FileExistsError):
    """Copying would overwrite files that differ from the examples (``paths``)."""

    def __init__(self, paths: list[Path]) -> None:
        self.paths = paths
        super().__init__(
            f"{len(paths)} file(s) already exist with other content and are kept: "
            + ", ".join(_shown(p) for p in paths)
            + " (choose another folder, or overwrite them with --force; a symbolic link is then "
            "replaced by the file, the file it points to is not touched)"
        )


def _shown(path: Path) -> str:
    return f"{path} (a symbolic link to {os.readlink(path)})" if path.is_symlink() else str(path)


def locate_examples(package_dir: Path = _HERE, repo_root: Path = _HERE.parents[1]) -> Path:
    """The examples folder: ``package_dir / "scenarios"`` when installed, else the checkout's
    ``scenarios/``."""
    installed = package_dir / "scenarios"
    return installed if (installed / "quickstart.toml").is_file() else repo_root / "scenarios"


#: The example scenarios' folder, see :func:`locate_examples`.
EXAMPLES_DIR = locate_examples()


def example_files(folder: Path = EXAMPLES_DIR) -> list[Path]:
    """The example files, relative to ``folder``, sorted (empty when the folder is missing)."""
    found = {p.relative_to(folder) for pattern in EXAMPLE_PATTERNS for p in folder.glob(pattern)}
    return sorted(rel for rel in found if (folder / rel).is_file())


def copy_examples(out: str | os.PathLike, force: bool = False) -> list[tuple[Path, str]]:
    """Copy the example scenarios into ``out`` (created if needed).

    Parameters
    ----------
    out : path-like
        Target folder.
    force : bool
        Overwrite files whose content differs from the example.

    Returns
    -------
    list of (Path, str)
        Each target file and what happened to it: ``"copied"``, ``"unchanged"`` (already identical) or
        ``"overwritten"``.

    Raises
    ------
    FileNotFoundError
        No example files (a broken installation).
    ExamplesExist
        Some targets differ from the examples and ``force`` is false; nothing was copied.
    OSError
        ``out`` cannot be created or written.
    """
    files = example_files(EXAMPLES_DIR)
    if not files:
        raise FileNotFoundError(f"no example scenarios in {EXAMPLES_DIR} (reinstall gearcosim)")
    out = Path(out).expanduser()
    plan = []
    for rel in files:
        src, dst = EXAMPLES_DIR / rel, out / rel
        for sub in [out / part for part in rel.parents if part != Path(".")][::-1]:
            if sub.is_symlink():
                raise IsADirectoryError(
                    f"{sub} is a symbolic link (to {os.readlink(sub)}): the examples are not written "
                    "through it; remove it, or choose another folder"
                )
            if sub.exists() and not sub.is_dir():
                raise NotADirectoryError(f"{sub} exists and is not a folder; choose another folder")
        if dst.is_symlink():
            action = "overwritten"  # the link itself is replaced, never the file it points to
        elif dst.exists() and not dst.is_file():
            raise IsADirectoryError(f"{dst} exists and is not a file; choose another folder")
        elif dst.is_file() and dst.read_bytes() == src.read_bytes():
            action = "unchanged"
        elif dst.exists():
            action = "overwritten"
        else:
            action = "copied"
        plan.append((src, dst, action))
    clashes = [dst for _, dst, action in plan if action == "overwritten"]
    if clashes and not force:
        raise ExamplesExist(clashes)
    for src, dst, action in plan:
        if action != "unchanged":
            dst.parent.mkdir(parents=True, exist_ok=True)
            # a new file moved over the name: a symbolic link there is replaced, its target untouched
            write_atomic(dst, partial(shutil.copyfile, src))
    return [(dst, action) for _, dst, action in plan]
