"""Build RigidRotor.fmu, the C gear-side stand-in of scenarios/rigid_rotor.toml, from its source.

The FMU is ``rigid_rotor.c`` (the model and the FMI 2.0 functions) and ``rigid_rotor.xml`` (its
modelDescription.xml, written by hand), both next to this file. Build it with

    python scenarios/user_fmus/build_rigid_rotor.py              # -> build/user_fmus/RigidRotor.fmu
    python scenarios/user_fmus/build_rigid_rotor.py --out DIR    # -> DIR/RigidRotor.fmu

(in a copy made by ``gearcosim examples --out ex``: ``python ex/user_fmus/build_rigid_rotor.py``). Without
``--out`` the FMU goes where the scenario's relative path ``../build/user_fmus/RigidRotor.fmu`` points:
``build/user_fmus`` beside the folder of the scenarios. It needs a C compiler (``cc``/``gcc`` or ``$CC``)
and fmpy (for the FMI 2.0 headers); gearcosim's C-FMU helper
(:func:`gearcosim.builtin.c_fmu.build_c_fmu`) compiles a 64-bit Linux binary, checks that it needs only
libc and libm, and writes the zip atomically, with the source and the FMI headers in ``sources/``.

By hand, without gearcosim (Linux; ``FMI`` = the folder of fmi2Functions.h, e.g. fmpy's ``c-code``)::

    mkdir -p RigidRotor/binaries/linux64
    cc -shared -fPIC -O2 -std=c99 -I"$FMI" rigid_rotor.c -o RigidRotor/binaries/linux64/RigidRotor.so -lm
    cp rigid_rotor.xml RigidRotor/modelDescription.xml
    (cd RigidRotor && zip -r ../RigidRotor.fmu .)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gearcosim.builtin.c_fmu import CBuildError, build_c_fmu

HERE = Path(__file__).resolve().parent
#: The C source and the model description of the FMU.
SOURCE = HERE / "rigid_rotor.c"
MODEL_DESCRIPTION = HERE / "rigid_rotor.xml"
#: Where the example scenario (``../build/user_fmus/RigidRotor.fmu``, relative to it) looks for the FMU.
DEFAULT_OUT = HERE.parent.parent / "build" / "user_fmus"
MODEL_IDENTIFIER = "RigidRotor"


def build(out_dir: str | Path = DEFAULT_OUT) -> Path:
    """Compile ``rigid_rotor.c`` and write ``out_dir/RigidRotor.fmu``.

    Parameters
    ----------
    out_dir : str or Path
        The output folder (created).

    Returns
    -------
    Path
        The FMU.

    Raises
    ------
    gearcosim.builtin.c_fmu.CBuildError
        No C compiler, a compiler error (with its messages), or a binary needing another library.
    """
    return build_c_fmu(
        Path(out_dir) / f"{MODEL_IDENTIFIER}.fmu",
        model_description=MODEL_DESCRIPTION.read_text(encoding="utf-8"),
        model_identifier=MODEL_IDENTIFIER,
        fmi_version="2.0",
        sources=[SOURCE],
    )


def main(argv: list[str] | None = None) -> int:
    """Command line: build the FMU; 0 on success, 2 (and the reason on stderr) on failure."""
    parser = argparse.ArgumentParser(description="Build RigidRotor.fmu (the C gear-side stand-in).")
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})"
    )
    args = parser.parse_args(argv)
    try:
        path = build(args.out)
    except (CBuildError, OSError) as exc:
        print(f"error: cannot build {MODEL_IDENTIFIER}.fmu: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
