"""Compile C sources into an FMU: the one helper for every FMU of this project written in C.

:func:`build_c_fmu` takes a model description (text), the C sources and the resources, compiles the
platform binary with the system C compiler (``-shared -fPIC -O2``, linking libc and libm only unless told
otherwise), checks the binary's dynamic section, and writes the ``.fmu`` zip atomically (a temporary
name in the output folder, then :func:`os.replace`, so a concurrent reader never sees half a file). The
sources and the FMI headers go into the FMU's ``sources/`` folder, so a user can rebuild the binary for
another platform.

Used by :mod:`gearcosim.builtin.standalone` (the standalone damper FMU) and by tests that build small C
FMUs. Only Linux binaries are compiled here (``binaries/linux64`` for FMI 2.0, ``binaries/x86_64-linux``
for FMI 3.0); the shipped sources build elsewhere with CMake (docs/standalone_fmu.md).
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path

from gearcosim.files import write_atomic

__all__ = [
    "FMI_HEADERS",
    "CBuildError",
    "binary_dir",
    "build_c_fmu",
    "c_compiler",
    "compile_shared_library",
    "elf_needed",
    "fmi_headers_dir",
    "write_fmu",
]

#: The standard headers of each FMI version (shipped with fmpy, BSD-2-Clause, copied into sources/).
FMI_HEADERS: dict[str, tuple[str, ...]] = {
    "2.0": ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    "3.0": ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}

#: Shared libraries a binary may need by default: the C runtime and its maths library.
DEFAULT_ALLOWED_LIBRARIES = ("libc.so", "libm.so")


class CBuildError(RuntimeError):
    """Building a C FMU failed: no compiler, a compiler error (its output is in the message), or a binary
    that needs a library it may not."""


def fmi_headers_dir() -> Path:
    """The folder of the FMI 2.0 and 3.0 C headers (``fmpy/c-code``)."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise CBuildError(f"the FMI headers are missing from fmpy's installation ({folder})")
    return folder


def c_compiler() -> str:
    """The C compiler: ``$CC``, else ``cc`` or ``gcc`` on the PATH."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise CBuildError("no C compiler found: install gcc (or another C99 compiler) or set CC")
    return cc


def binary_dir(fmi_version: str) -> str:
    """The ``binaries/`` subfolder of this platform's binary for ``fmi_version`` (``"2.0"``/``"3.0"``)."""
    if fmi_version not in FMI_HEADERS:
        raise ValueError(f"fmi_version must be one of {sorted(FMI_HEADERS)}; got {fmi_version!r}")
    if not sys.platform.startswith("linux") or struct.calcsize("P") != 8:
        raise CBuildError(
            f"compiling FMU binaries here is supported on 64-bit Linux only (this is {sys.platform}); build "
            "on other platforms from the FMU's sources/ with CMake (docs/standalone_fmu.md)"
        )
    return "linux64" if fmi_version == "2.0" else "x86_64-linux"


def compile_shared_library(
    sources: Sequence[str | os.PathLike],
    output: str | os.PathLike,
    include_dirs: Sequence[str | os.PathLike] = (),
    defines: Mapping[str, str] | None = None,
    flags: Sequence[str] = ("-O2",),
    libraries: Sequence[str] = ("m",),
    compiler: str | None = None,
) -> Path:
    """Compile C sources into one shared library (``cc -shared -fPIC -std=c99``).

    Parameters
    ----------
    sources : sequence of path-like
        The ``.c`` files.
    output : path-like
        The library to write (its folder must exist).
    include_dirs : sequence of path-like
        ``-I`` folders.
    defines : mapping of str to str, optional
        ``-DNAME=VALUE`` macros.
    flags : sequence of str
        Further compiler flags (default ``-O2``; the FMU build adds ``-fvisibility=hidden``).
    libraries : sequence of str
        ``-l`` libraries (default the maths library).
    compiler : str, optional
        The compiler (default :func:`c_compiler`).

    Returns
    -------
    Path
        ``output``.

    Raises
    ------
    CBuildError
        No compiler, or the compiler failed (with its messages).
    """
    cc = compiler or c_compiler()
    cmd = [cc, "-shared", "-fPIC", "-std=c99", *flags]
    cmd += [f"-I{d}" for d in include_dirs]
    cmd += [f"-D{k}={v}" for k, v in (defines or {}).items()]
    cmd += [str(s) for s in sources] + ["-o", str(output)] + [f"-l{lib}" for lib in libraries]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except FileNotFoundError as exc:
        raise CBuildError(f"C compiler {cc!r} not found ({exc}); install gcc or set CC") from exc
    if r.returncode != 0:
        raise CBuildError(f"compiling {Path(output).name} failed ({' '.join(cmd)}):\n{r.stderr.strip()}")
    return Path(output)


def elf_needed(path: str | os.PathLike) -> list[str]:
    """The ``DT_NEEDED`` entries (shared libraries a binary links) of a 64-bit little-endian ELF file.

    Raises
    ------
    ValueError
        If the file is not such an ELF file or has no dynamic section.
    """
    data = Path(path).read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        raise ValueError(f"{path}: not a 64-bit little-endian ELF file")
    (shoff,) = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)]
    dynamic = [s for s in sections if s[1] == 6]  # SHT_DYNAMIC
    if not dynamic:
        raise ValueError(f"{path}: no dynamic section")
    _, _, _, _, off, size, link, _, _, entsize = dynamic[0]
    strtab_off = sections[link][4]
    needed = []
    for i in range(size // (entsize or 16)):
        tag, val = struct.unpack_from("<qQ", data, off + i * 16)
        if tag == 0:
            break
        if tag == 1:  # DT_NEEDED
            end = data.index(b"\0", strtab_off + val)
            needed.append(data[strtab_off + val : end].decode())
    return needed


def write_fmu(fmu_path: str | os.PathLike, files: Mapping[str, bytes | str | os.PathLike]) -> Path:
    """Write an FMU zip atomically from ``{archive name: bytes or a file path}`` (deflated).

    Parameters
    ----------
    fmu_path : path-like
        The ``.fmu`` file (its folder is created).
    files : mapping
        Archive names (forward slashes, e.g. ``"binaries/linux64/M.so"``) to contents.
    """
    fmu_path = Path(fmu_path)
    fmu_path.parent.mkdir(parents=True, exist_ok=True)

    def write(tmp: Path) -> None:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for name in sorted(files):
                content = files[name]
                if isinstance(content, bytes):
                    zf.writestr(name, content)
                else:
                    zf.write(content, name)

    write_atomic(fmu_path, write)  # with the umask's mode, as any file
    return fmu_path


def build_c_fmu(
    fmu_path: str | os.PathLike,
    *,
    model_description: str,
    model_identifier: str,
    fmi_version: str,
    sources: Sequence[str | os.PathLike],
    headers: Sequence[str | os.PathLike] = (),
    generated: Mapping[str, bytes] | None = None,
    resources: Mapping[str, bytes | str | os.PathLike] | None = None,
    extra_files: Mapping[str, bytes | str | os.PathLike] | None = None,
    allowed_libraries: Sequence[str] = DEFAULT_ALLOWED_LIBRARIES,
    compiler: str | None = None,
) -> Path:
    """Compile C sources into a co-simulation FMU and write it atomically.

    Parameters
    ----------
    fmu_path : path-like
        The ``.fmu`` to write.
    model_description : str
        The ``modelDescription.xml`` text.
    model_identifier : str
        The binary's name (``binaries/<platform>/<model_identifier>.so``).
    fmi_version : {"2.0", "3.0"}
        Selects the binary folder and the FMI headers copied into ``sources/``.
    sources : sequence of path-like
        The ``.c`` files, compiled together and copied into ``sources/``.
    headers : sequence of path-like
        Project headers copied into ``sources/`` (their folders are on the include path).
    generated : mapping of str to bytes, optional
        Generated files (e.g. a configuration header) written next to the sources, compiled with them and
        copied into ``sources/``.
    resources : mapping, optional
        ``{name under resources/: bytes or a path}``.
    extra_files : mapping, optional
        Any other archive entries (e.g. ``"sources/CMakeLists.txt"``).
    allowed_libraries : sequence of str
        Prefixes of the shared libraries the binary may need (default libc and libm).
    compiler : str, optional
        The C compiler (default :func:`c_compiler`).

    Returns
    -------
    Path
        ``fmu_path``.

    Raises
    ------
    CBuildError
        No compiler, a compiler error, or a binary needing a library outside ``allowed_libraries``.
    """
    fmi_headers = fmi_headers_dir()
    platform = binary_dir(fmi_version)
    sources = [Path(s) for s in sources]
    headers = [Path(h) for h in headers]
    generated = dict(generated or {})
    names = [p.name for p in (*sources, *headers)] + list(generated)
    if len(set(names)) != len(names):
        raise ValueError(f"source and header names must be unique: {names}")
    with tempfile.TemporaryDirectory(prefix="gcs_cfmu_") as tmp:
        binary = _compile_binary(
            Path(tmp),
            model_identifier,
            sources,
            headers,
            generated,
            fmi_headers=fmi_headers,
            allowed_libraries=allowed_libraries,
            compiler=compiler,
        )
        files: dict[str, bytes | str | os.PathLike] = {
            "modelDescription.xml": model_description.encode("utf-8"),
            f"binaries/{platform}/{model_identifier}.so": binary.read_bytes(),
        }
        files.update(_source_entries(sources, headers, generated, fmi_version, fmi_headers))
        for name, resource in (resources or {}).items():
            files[f"resources/{name}"] = resource
        files.update(extra_files or {})
        return write_fmu(fmu_path, files)


def _source_entries(
    sources: list[Path],
    headers: list[Path],
    generated: Mapping[str, bytes],
    fmi_version: str,
    fmi_headers: Path,
) -> dict[str, bytes | str | os.PathLike]:
    """The archive's ``sources/`` entries: the sources, headers, generated files and FMI headers."""
    files: dict[str, bytes | str | os.PathLike] = {}
    for p in (*sources, *headers):
        files[f"sources/{p.name}"] = p
    for name, content in generated.items():
        files[f"sources/{name}"] = content
    for name in FMI_HEADERS[fmi_version]:
        files[f"sources/{name}"] = fmi_headers / name
    return files


def _compile_binary(
    tmp: Path,
    model_identifier: str,
    sources: list[Path],
    headers: list[Path],
    generated: Mapping[str, bytes],
    *,
    fmi_headers: Path,
    allowed_libraries: Sequence[str],
    compiler: str | None,
) -> Path:
    """Compile the ``sources`` (and the ``generated`` ``.c`` files, written into ``tmp/generated``)
    into ``tmp/<model_identifier>.so``; :class:`CBuildError` when it needs a library outside
    ``allowed_libraries``."""
    gen_dir = tmp / "generated"
    gen_dir.mkdir()
    for name, content in generated.items():
        (gen_dir / name).write_bytes(content)
    binary = tmp / f"{model_identifier}.so"
    include_dirs = [
        gen_dir,
        *sorted({h.parent for h in headers} | {s.parent for s in sources}),
        fmi_headers,
    ]
    compile_shared_library(
        [*sources, *(gen_dir / n for n in generated if n.endswith(".c"))],
        binary,
        include_dirs=include_dirs,
        flags=("-O2", "-fvisibility=hidden"),
        compiler=compiler,
    )
    needed = elf_needed(binary)
    bad = [lib for lib in needed if not lib.startswith(tuple(allowed_libraries))]
    if bad:
        raise CBuildError(
            f"{model_identifier}: the binary needs {bad}; allowed: {list(allowed_libraries)} (check the "
            "sources' includes and the compiler's default libraries)"
        )
    return binary
