"""Build the standalone damper FMUs: ``ErsfdDamperStandalone.fmu`` (FMI 2.0) and ``...Standalone3.fmu`` (3.0).

A C co-simulation FMU over the trained RBF surrogates of ``ersfd`` (docs/standalone_fmu.md): no Python on
the host. This module

- takes the variables (names, descriptions with units, start values, allowed String values) from the
  Python slave's tables (``ersfd_damper_slave.INPUTS``, ``REAL_PARAMS``, ``INT_PARAMS``,
  ``STRING_PARAMS``, ``OUTPUTS``), so both damper FMUs have the same interface, and checks them
  against the value references compiled into the C core (``gcs_ersfd_damper.h``);
- packs every surrogate (the shipped ``ersfd/data/*.npz`` and any given ones) into a ``.gcsur`` resource:
  the trained-for parameters, ``ERSFDSurrogate.packed()`` and the h_min geometry, with a checksum;
- writes ``modelDescription.xml`` (2.0 or 3.0, with units and a DefaultExperiment), the generated
  ``gcs_config.h`` (instantiation token, start values) and, for FMI 3.0, ``sources/buildDescription.xml``;
- compiles the Linux binary with the system C compiler through :func:`gearcosim.builtin.c_fmu.build_c_fmu`
  (libc and libm only, checked) and zips the FMU atomically.

An FMU is rebuilt only when it is missing, older than a source (C files, this module, the slave module)
or holds another set of surrogates (compared by content, in index order: a surrogate file retrained or
touched is checked by its bytes, not its time; a copy under another name is the same build);
``force=True`` rebuilds it.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import uuid
import zipfile
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape, quoteattr

from gearcosim.builtin.c_fmu import build_c_fmu
from gearcosim.builtin.catalog import FMU_SOURCES, REPO_ROOT, SOURCES_ROOT, load_slave_class
from gearcosim.builtin.standalone_resources import (
    PackedSurrogate,
    RingSet,
    pack_ring,
    pack_surrogate,
    pack_surrogates,
    parse_ring_set,
    ring_sets,
    surrogate_sources,
)
from gearcosim.files import fmu_archive_problem
from gearcosim.status import step

__all__ = [
    "C_SOURCE_DIR",
    "STANDALONE_FMUS",
    "PackedSurrogate",
    "RingSet",
    "build_standalone",
    "c_sources",
    "model_description",
    "pack_ring",
    "pack_surrogate",
    "pack_surrogates",
    "parse_ring_set",
    "ring_sets",
    "standalone_variables",
]

#: The C sources (kernel, instance core, the FMI interfaces, CMakeLists.txt).
C_SOURCE_DIR = SOURCES_ROOT / "ersfd_standalone" / "src"
_CORE = (
    "gcs_ersfd_surrogate.c",
    "gcs_ersfd_hmin.c",
    "gcs_ersfd_damper.c",
    "gcs_ersfd_library.c",
    "gcs_ersfd_ring.c",
    "gcs_ersfd_ring_dynamics.c",
    "gcs_ersfd_ring_rate.c",
    "gcs_ersfd_ring_library.c",
    "gcs_ersfd_resource.c",
    "gcs_ersfd_common.c",
    "gcs_fmi_core.c",
)
_HEADERS = (
    "gcs_ersfd_surrogate.h",
    "gcs_ersfd_damper.h",
    "gcs_ersfd_internal.h",
    "gcs_ersfd_ring.h",
    "gcs_ersfd_ring_internal.h",
    "gcs_ersfd_resource.h",
    "gcs_fmi_core.h",
)
#: The FMI interface sources and headers of each version.
_INTERFACE = {
    "2.0": (("gcs_fmi2.c",), ()),
    "3.0": (("gcs_fmi3.c", "gcs_fmi3_unsupported.c"), ()),
}

#: FMU name -> (FMI version, model identifier).
STANDALONE_FMUS: dict[str, tuple[str, str]] = {
    "ErsfdDamperStandalone": ("2.0", "ErsfdDamperStandalone"),
    "ErsfdDamperStandalone3": ("3.0", "ErsfdDamperStandalone3"),
}

#: Variable names in value-reference order, as compiled into gcs_ersfd_damper.h (the FMI 3.0 numbering; time:
#: FMI 3.0 only). Those of ErsfdDamper.fmu, in its order, then saturated.
C_VARIABLES = (
    *("x", "y", "vx", "vy"),
    *("L", "mu", "h_boss", "c1", "c2", "boss_width", "Rj", "t", "E", "theta0", "eps_limit"),
    *("n_boss", "n_theta", "n_z"),
    *("model", "backend", "film", "journal_force", "contact", "feed_holes"),
    *("Fx", "Fy", "eps", "beta", "h_min", "p_max_inner", "p_max_outer", "Fx_outer", "Fy_outer"),
    *("ring", "k_contact", "interference", "n_per", "ring_inertia", "ring_inputs_at_step_end"),
    *(f"ring_in_{k}" for k in range(8)),
    *(f"ring_out_{k}" for k in range(8)),
    "ring_max_step",
    "surrogate_file",  # the Python FMU's 56: not a variable of the standalone FMUs (surrogates packed)
    "saturated",
)
_TIME_VR = len(C_VARIABLES)
#: The Python FMU's variables that the standalone FMUs do not have; their value references stay unused.
_NOT_HERE = ("surrogate_file",)
#: FMI 2.0 value references are unique per type only: saturated (Boolean) keeps 33 there, as before the
#: ring's variables (33 is also the String ``ring``); FMI 3.0's are unique over all variables.
_FMI2_VR = {"saturated": 33}

#: The SI units of the variable descriptions (``[...]`` at their end), as FMI unit definitions.
_UNITS: dict[str, tuple[str, dict[str, int]]] = {
    "1": ("1", {}),  # dimensionless (eps, eps_limit), as the Python FMU declares it
    "m": ("m", {"m": 1}),
    "m/s": ("m/s", {"m": 1, "s": -1}),
    "N": ("N", {"kg": 1, "m": 1, "s": -2}),
    "rad": ("rad", {"rad": 1}),
    "Pa": ("Pa", {"kg": 1, "m": -1, "s": -2}),
    "Pa s": ("Pa.s", {"kg": 1, "m": -1, "s": -1}),
    "N/m": ("N/m", {"kg": 1, "s": -2}),
    "s": ("s", {"s": 1}),
}
_LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with status warning."),
    ("logStatusDiscard", "Log messages with status discard (a refused step: contact)."),
    ("logStatusError", "Log messages with status error (refused parameters, non-finite inputs, call order)."),
    ("logStatusFatal", "Log messages with status fatal."),
    ("logAll", "Log all messages."),
)
#: Descriptions that differ from the Python FMU's: what the standalone FMU refuses.
_OVERRIDES = {
    "model": "damper model: the elastic ring SFD; flsfd is refused here (no surrogate; see ErsfdDamper.fmu)",
    "backend": (
        "the RBF surrogate trained for these settings (refused if none); auto = the same here; full (the "
        "Reynolds solve) is refused here (ErsfdDamper.fmu runs it)"
    ),
}
#: The Python FMU's (``ErsfdDamper.default_experiment``): 1e-5 s, the time scale of the coupled system
#: (docs/standalone_fmu.md, "Metadata parity").
_DEFAULT_EXPERIMENT = {"startTime": "0", "stopTime": "0.01", "stepSize": "1e-05"}

# ------------------------------------------------------------------------------------------------
# variables
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FmuVariable:
    """One variable of the standalone FMUs (value reference = position in :data:`C_VARIABLES`)."""

    name: str
    vr: int
    type: str  # Real, Integer, Boolean, String
    causality: str
    variability: str
    start: Any
    description: str
    initial: str | None = None
    allowed: tuple[str, ...] = ()

    @property
    def unit(self) -> str | None:
        """FMI unit name from the ``[...]`` at the end of the description, or None."""
        if self.type != "Real" or not self.description.endswith("]"):
            return None
        known = _UNITS.get(self.description[self.description.rindex("[") + 1 : -1])
        return known[0] if known else None


def standalone_variables() -> list[FmuVariable]:
    """The variables of both standalone FMUs, from the Python damper slave's tables.

    Raises
    ------
    RuntimeError
        If the slave's variables no longer match the value references compiled into the C core.
    """
    slave = sys.modules[load_slave_class("ersfd_damper").__module__]
    out: list[FmuVariable] = []
    names: list[str] = []

    def add(name: str, *args: Any, **kw: Any) -> None:
        out.append(FmuVariable(name, len(names), *args, **kw))
        names.append(name)

    for name, desc in slave.INPUTS.items():
        add(name, "Real", "input", "continuous", 0.0, desc)
    for name, (default, desc) in slave.REAL_PARAMS.items():
        add(name, "Real", "parameter", "fixed", float(default), desc)
    for name, (default, desc) in slave.INT_PARAMS.items():
        add(name, "Integer", "parameter", "fixed", int(default), desc)
    for name, (default, allowed, desc) in slave.STRING_PARAMS.items():
        desc = f"{_OVERRIDES.get(name, desc)} [{' | '.join(allowed)}]"
        add(name, "String", "parameter", "fixed", default, desc, allowed=tuple(allowed))
    h_boss = float(slave.REAL_PARAMS["h_boss"][0])
    rest = {"h_min": h_boss}  # the centred journal at rest (the slave's _set_rest_outputs)
    for name, desc in slave.OUTPUTS.items():
        add(name, "Real", "output", "continuous", rest.get(name, 0.0), desc, initial="exact")
    types = {str: "String", float: "Real", int: "Integer", bool: "Boolean"}
    for name, (default, allowed, desc) in slave.RING_PARAMS.items():
        text = f"{desc} [{' | '.join(allowed)}]" if allowed else desc
        add(name, types[type(default)], "parameter", "fixed", default, text, allowed=tuple(allowed or ()))
    add("ring_inputs_at_step_end", "Boolean", "parameter", "fixed", False, slave.STEP_END_DESCRIPTION)
    for name, desc in slave.RING_OUTPUTS.items():
        add(name, "Real", "output", "continuous", 0.0, desc, initial="exact")
    add("ring_max_step", "Real", "parameter", "fixed", float(slave.RING_MAX_STEP), slave.MAX_STEP_DESCRIPTION)
    if hasattr(slave, "SURROGATE_FILE_DESCRIPTION"):  # registered after ring_max_step: its value reference
        names.append("surrogate_file")
    add(
        "saturated",
        "Boolean",
        "output",
        "discrete",
        False,
        "the state was clamped onto the surrogate's eps_max (contact = saturate)",
        initial="exact",
    )
    if tuple(names) != C_VARIABLES:
        raise RuntimeError(
            "the Python damper slave's variables no longer match the value references of the C core "
            f"(fmus/ersfd_standalone/src/gcs_ersfd_damper.h): slave {tuple(names)}, C {C_VARIABLES}"
        )
    return out


# ------------------------------------------------------------------------------------------------
# model description and generated files
# ------------------------------------------------------------------------------------------------
def _attrs(**kw: Any) -> str:
    return "".join(f" {k}={quoteattr(str(v))}" for k, v in kw.items() if v is not None)


def _start_text(v: FmuVariable) -> str:
    if v.type == "Real":
        return repr(float(v.start))
    if v.type == "Boolean":
        return "true" if v.start else "false"
    return str(v.start)


def _unit_definitions(variables: Sequence[FmuVariable], extra: Iterable[str] = ()) -> list[str]:
    used = {v.unit for v in variables if v.unit} | set(extra)
    lines = ["  <UnitDefinitions>"]
    for name, base in _UNITS.values():
        if name in used:
            lines.append(f"    <Unit name={quoteattr(name)}><BaseUnit{_attrs(**base)}/></Unit>")
    return [*lines, "  </UnitDefinitions>"]


def _log_categories() -> list[str]:
    lines = ["  <LogCategories>"]
    lines += [f"    <Category{_attrs(name=n, description=d)}/>" for n, d in _LOG_CATEGORIES]
    return [*lines, "  </LogCategories>"]


def model_description(
    fmi_version: str,
    token: str,
    variables: Sequence[FmuVariable],
    surrogates: Sequence[PackedSurrogate],
    rings: Sequence[PackedSurrogate] = (),
) -> str:
    """The ``modelDescription.xml`` of the FMI 2.0 or 3.0 standalone FMU.

    Parameters
    ----------
    fmi_version : {"2.0", "3.0"}
    token : str
        GUID (FMI 2.0) / instantiation token (FMI 3.0); the binary checks it.
    variables : sequence of FmuVariable
        :func:`standalone_variables`.
    surrogates : sequence of PackedSurrogate
        The shipped surrogates (named in the description).
    rings : sequence of PackedSurrogate
        The shipped elastic rings (:func:`pack_ring`; named in the description).
    """
    fmi3 = fmi_version == "3.0"
    lines = ['<?xml version="1.0" encoding="UTF-8"?>']
    lines += _description_head(fmi_version, token, _description_text(surrogates, rings))
    lines += _unit_definitions(variables, extra=("s",) if fmi3 else ())
    lines += _log_categories()
    lines.append(f"  <DefaultExperiment{_attrs(**_DEFAULT_EXPERIMENT)}/>")
    lines += _model_variables(variables, fmi3)
    lines += _model_structure(variables, fmi3)
    lines += ["</fmiModelDescription>", ""]
    return "\n".join(lines)


def _description_text(surrogates: Sequence[PackedSurrogate], rings: Sequence[PackedSurrogate]) -> str:
    """The FMU's ``description``: what it is, and the surrogates and elastic rings it ships."""
    hb = sorted({f"{s.info['film']} h_boss = {s.info['params']['h_boss'] * 1e3:.2f} mm" for s in surrogates})
    rb = sorted(
        {f"h_boss = {r.info['params']['h_boss'] * 1e3:.2f} mm n_per = {r.info['n_per']}" for r in rings}
    )
    return (
        "Elastic ring squeeze film damper (ERSFD): the trained RBF surrogates of ErsfdDamper.fmu and its "
        f"elastic ring in C, no Python on the host (SI units). Surrogates: {', '.join(hb)}"
        + (f". Elastic rings (2pi film): {', '.join(rb)}" if rb else "")
    )


def _description_head(fmi_version: str, token: str, description: str) -> list[str]:
    """The ``fmiModelDescription`` start tag and its ``CoSimulation`` element (FMI 2.0: with the
    source files)."""
    name = next(n for n, (v, _) in STANDALONE_FMUS.items() if v == fmi_version)
    _, model_id = STANDALONE_FMUS[name]
    interface = _INTERFACE[fmi_version][0]
    lines: list[str] = []
    common = dict(modelName="ErsfdDamperStandalone", description=description, author="gearcosim")
    common.update(generationTool="gearcosim.builtin.standalone", variableNamingConvention="structured")
    if fmi_version == "3.0":
        lines.append(f"<fmiModelDescription{_attrs(fmiVersion='3.0', instantiationToken=token, **common)}>")
        cs = dict(
            modelIdentifier=model_id,
            canHandleVariableCommunicationStepSize="true",
            canGetAndSetFMUState="true",
            canSerializeFMUState="true",
            canBeInstantiatedOnlyOncePerProcess="false",
            needsExecutionTool="false",
            hasEventMode="false",
            providesIntermediateUpdate="false",
            maxOutputDerivativeOrder="0",
        )
        lines.append(f"  <CoSimulation{_attrs(**cs)}/>")
    else:
        head = _attrs(fmiVersion="2.0", guid=token, numberOfEventIndicators=0, **common)
        lines.append(f"<fmiModelDescription{head}>")
        cs = dict(
            modelIdentifier=model_id,
            needsExecutionTool="false",
            canHandleVariableCommunicationStepSize="true",
            canInterpolateInputs="false",
            maxOutputDerivativeOrder="0",
            canRunAsynchronuously="false",
            canBeInstantiatedOnlyOncePerProcess="false",
            canNotUseMemoryManagementFunctions="false",
            canGetAndSetFMUstate="true",
            canSerializeFMUstate="true",
            providesDirectionalDerivative="false",
        )
        lines.append(f"  <CoSimulation{_attrs(**cs)}>")
        lines.append("    <SourceFiles>")
        lines += [f"      <File name={quoteattr(f)}/>" for f in (*_CORE, *interface)]
        lines += ["    </SourceFiles>", "  </CoSimulation>"]
    return lines


def _model_variables(variables: Sequence[FmuVariable], fmi3: bool) -> list[str]:
    """The ``ModelVariables`` element (FMI 3.0: with the independent ``time``, s)."""
    lines = ["  <ModelVariables>"]
    if fmi3:
        time_var = _attrs(
            name="time",
            valueReference=_TIME_VR,
            description="simulation time [s]",
            causality="independent",
            variability="continuous",
            unit="s",
        )
        lines.append(f"    <Float64{time_var}/>")
    for v in variables:
        vr = v.vr if fmi3 else _FMI2_VR.get(v.name, v.vr)
        kw = dict(name=v.name, valueReference=vr, description=v.description, causality=v.causality)
        kw.update(variability=v.variability, initial=v.initial)
        if fmi3:
            tag = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}[v.type]
            if v.type == "String":
                lines.append(f"    <{tag}{_attrs(**kw)}><Start{_attrs(value=v.start)}/></{tag}>")
            else:
                lines.append(f"    <{tag}{_attrs(**kw, start=_start_text(v), unit=v.unit)}/>")
        else:
            lines.append(f"    <ScalarVariable{_attrs(**kw)}>")
            lines.append(f"      <{v.type}{_attrs(start=_start_text(v), unit=v.unit)}/>")
            lines.append("    </ScalarVariable>")
    lines.append("  </ModelVariables>")
    return lines


def _model_structure(variables: Sequence[FmuVariable], fmi3: bool) -> list[str]:
    """The ``ModelStructure`` element: each output and the inputs it depends on."""
    inputs = [v for v in variables if v.causality == "input"]
    lines = ["  <ModelStructure>"]
    index = {v.name: i + 1 for i, v in enumerate(variables)}  # FMI 2.0: the 1-based position in the list
    if not fmi3:
        lines.append("    <Outputs>")
    for v in variables:
        if v.causality != "output":
            continue
        deps = inputs[:2] if v.name in ("eps", "beta", "h_min", "saturated") else inputs
        if fmi3:
            dep = " ".join(str(d.vr) for d in deps)
            lines.append(
                f"    <Output{_attrs(valueReference=v.vr, dependencies=dep)}"
                f"{_attrs(dependenciesKind=' '.join(['dependent'] * len(deps)))}/>"
            )
        else:
            dep = " ".join(str(index[d.name]) for d in deps)
            lines.append(
                f"      <Unknown{_attrs(index=index[v.name], dependencies=dep)}"
                f"{_attrs(dependenciesKind=' '.join(['dependent'] * len(deps)))}/>"
            )
    if not fmi3:
        lines.append("    </Outputs>")
    lines.append("  </ModelStructure>")
    return lines


def _c_string(s: str) -> str:
    return json.dumps(s)  # a valid C string literal for plain ASCII text


def config_header(model_identifier: str, token: str, variables: Sequence[FmuVariable]) -> bytes:
    """The generated ``gcs_config.h``: identity, start values and allowed values for the C core."""
    from ersfd import ERSFD

    by = {v.name: v for v in variables}
    reals = [v for v in variables if v.causality == "parameter" and v.type == "Real"]
    ints = [v for v in variables if v.causality == "parameter" and v.type == "Integer"]
    strings = [v for v in variables if v.causality == "parameter" and v.type == "String"]
    bools = [v for v in variables if v.causality == "parameter" and v.type == "Boolean"]
    allowed = []
    for v in strings:
        if len(v.allowed) > 3:
            raise RuntimeError(
                f"parameter {v.name}: more than 3 allowed values; widen ALLOWED in gcs_ersfd_damper.c"
            )
        items = [_c_string(a) for a in v.allowed] + ["NULL"] * (4 - len(v.allowed))
        allowed.append("{" + ", ".join(items) + "}")
    grid = ERSFD.default_grid
    lines = [
        "/* Generated by gearcosim.builtin.standalone: do not edit (rebuild the FMU instead). */",
        "#ifndef GCS_CONFIG_H",
        "#define GCS_CONFIG_H",
        f"#define GCS_MODEL_IDENTIFIER {_c_string(model_identifier)}",
        f"#define GCS_TOKEN {_c_string(token)}",
        f"#define GCS_INDEX_FILE {_c_string('surrogates.txt')}",
        f"#define GCS_DEFAULT_N_THETA {grid.n_theta}",
        f"#define GCS_DEFAULT_N_Z {grid.n_z}",
        f"#define GCS_REAL_START_VALUES {', '.join(repr(float(v.start)) for v in reals)}",
        f"#define GCS_INT_START_VALUES {', '.join(str(int(v.start)) for v in ints)}",
        f"#define GCS_STRING_START_VALUES {', '.join(_c_string(v.start) for v in strings)}",
        f"#define GCS_BOOL_START_VALUES {', '.join('1' if v.start else '0' for v in bools)}",
        f"#define GCS_ALLOWED_VALUES {', '.join(allowed)}",
        f"#define GCS_H_MIN_START {float(by['h_min'].start)!r}",
        "#endif",
        "",
    ]
    return "\n".join(lines).encode()


def build_description(model_identifier: str, interface: Sequence[str]) -> bytes:
    """``sources/buildDescription.xml`` of the FMI 3.0 FMU (``interface``: its interface sources)."""
    files = "".join(f'\n      <SourceFile name="{escape(f)}"/>' for f in (*_CORE, *interface))
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
        f'  <BuildConfiguration modelIdentifier="{escape(model_identifier)}">\n'
        f'    <SourceFileSet language="C99">{files}\n    </SourceFileSet>\n'
        '    <Library name="m"/>\n  </BuildConfiguration>\n</fmiBuildDescription>\n'
    ).encode()


# ------------------------------------------------------------------------------------------------
# build
# ------------------------------------------------------------------------------------------------
def _source_files() -> list[Path]:
    here = Path(__file__).resolve()
    files = sorted(p for p in C_SOURCE_DIR.iterdir() if p.is_file())
    return [*files, here, here.with_name("c_fmu.py"), FMU_SOURCES["ErsfdDamper"].script]


def _shipped_index(fmu: Path) -> list[int | str] | None:
    """The CRC-32 of each surrogate resource of a built FMU, in its index order, then the names of its
    packed rings (None: unreadable)."""
    try:
        with zipfile.ZipFile(fmu) as zf:
            names = zf.read("resources/surrogates.txt").decode().split()
            rings = zf.read("resources/rings.txt").decode().split()
            return [zf.getinfo(f"resources/{n}").CRC for n in names] + rings
    except (OSError, KeyError, zipfile.BadZipFile):
        return None


def _is_stale(
    fmu: Path, inputs: Sequence[Path], packed: Sequence[PackedSurrogate], rings: Sequence[str] = ()
) -> bool:
    """Missing, older than an input, damaged, or shipping other surrogates than ``packed`` (by content
    and order, not by file name: a copy of a given file under another name is the same build) or other
    packed rings than ``rings`` (their names: a ring's content follows from the sources and its
    parameters, which its name identifies)."""
    if not fmu.is_file():
        return True
    built = fmu.stat().st_mtime
    if any(p.stat().st_mtime > built for p in inputs):
        return True
    shipped: list[int | str] = [zlib.crc32(p.data) for p in packed]
    return (
        _shipped_index(fmu) != [*shipped, *rings] or fmu_archive_problem(fmu) is not None
    )  # damaged: rebuilt


def build_standalone(
    out_dir: str | os.PathLike | None = None,
    force: bool = False,
    surrogates: Iterable[str | os.PathLike] = (),
    names: Iterable[str] = tuple(STANDALONE_FMUS),
    rings: Iterable[RingSet] = (),
) -> dict[str, Path]:
    """Build the standalone damper FMUs (each only if stale).

    Parameters
    ----------
    out_dir : path-like, optional
        Output folder (default ``build/fmus`` in the repository).
    force : bool
        Rebuild even if up to date.
    surrogates : iterable of path-like
        Surrogate files (``.npz``) to ship besides the ones in ``ersfd/data`` (e.g. trained with
        ``gearcosim surrogate train``).
    names : iterable of str
        Which FMUs (keys of :data:`STANDALONE_FMUS`).
    rings : iterable of RingSet
        Elastic rings to pack besides one per shipped surrogate geometry (``n_per`` 4): other
        parameters, grids or ``n_per`` (``gearcosim build-fmus --ring``).

    Returns
    -------
    dict of str to Path
        ``{"ErsfdDamperStandalone": ..., "ErsfdDamperStandalone3": ...}``.

    Raises
    ------
    gearcosim.builtin.c_fmu.CBuildError
        No C compiler or a failed compilation.
    """
    out = Path(out_dir) if out_dir is not None else REPO_ROOT / "build" / "fmus"
    sur_files = surrogate_sources(surrogates)
    inputs = _source_files()  # the surrogates: by content (_is_stale)
    packed: list[PackedSurrogate] | None = None
    packed_rings: list[PackedSurrogate] = []
    result: dict[str, Path] = {}
    rings = tuple(rings)
    for name in names:
        if name not in STANDALONE_FMUS:
            raise ValueError(f"unknown standalone FMU {name!r}; available: {', '.join(STANDALONE_FMUS)}")
        fmi_version, model_id = STANDALONE_FMUS[name]
        interface, interface_headers = _INTERFACE[fmi_version]
        fmu = out / f"{name}.fmu"
        if packed is None:
            packed = pack_surrogates(sur_files)
            wanted_rings = ring_sets(packed, rings)
        if not force and not _is_stale(fmu, inputs, packed, [r.name for r in wanted_rings]):
            result[name] = fmu
            continue
        if not packed_rings:
            packed_rings = [pack_ring(r) for r in wanted_rings]
        variables = standalone_variables()
        digest = hashlib.sha256()
        for p in (*_CORE, *_HEADERS, *interface, *interface_headers):
            digest.update((C_SOURCE_DIR / p).read_bytes())
        digest.update(model_description(fmi_version, "", variables, packed, packed_rings).encode())
        for s in (*packed, *packed_rings):
            digest.update(s.data)
        token = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"gearcosim:{name}:{digest.hexdigest()}")) + "}"
        with step(f"compiling {name}.fmu (C, FMI {fmi_version}) into {out}", after=0):
            result[name] = _compile(fmu, name, fmi_version, model_id, token, packed, packed_rings)
    return result


def c_sources(fmi_version: str) -> tuple[list[Path], list[Path]]:
    """The C sources and headers of the standalone FMU of ``fmi_version`` ("2.0" or "3.0"), without the
    generated ``gcs_config.h`` (:func:`config_header`) and the FMI headers."""
    interface, interface_headers = _INTERFACE[fmi_version]
    return (
        [C_SOURCE_DIR / p for p in (*_CORE, *interface)],
        [C_SOURCE_DIR / h for h in (*_HEADERS, *interface_headers)],
    )


def _compile(
    fmu: Path,
    name: str,
    fmi_version: str,
    model_id: str,
    token: str,
    packed: list[PackedSurrogate],
    rings: list[PackedSurrogate],
) -> Path:
    """Compile one standalone FMU (:func:`build_standalone`, which decided that it must be built)."""
    sources, headers = c_sources(fmi_version)
    variables = standalone_variables()
    resources: dict[str, bytes | str | os.PathLike] = {p.name: p.data for p in packed}
    resources["surrogates.txt"] = "".join(f"{p.name}\n" for p in packed).encode()
    resources["surrogates.json"] = json.dumps([p.info for p in packed], indent=2).encode()
    resources.update({r.name: r.data for r in rings})
    resources["rings.txt"] = "".join(f"{r.name}\n" for r in rings).encode()
    resources["rings.json"] = json.dumps([r.info for r in rings], indent=2).encode()
    extra: dict[str, bytes | str | os.PathLike] = {"sources/CMakeLists.txt": C_SOURCE_DIR / "CMakeLists.txt"}
    if fmi_version == "3.0":
        extra["sources/buildDescription.xml"] = build_description(model_id, _INTERFACE[fmi_version][0])
    return build_c_fmu(
        fmu,
        model_description=model_description(fmi_version, token, variables, packed, rings),
        model_identifier=model_id,
        fmi_version=fmi_version,
        sources=sources,
        headers=headers,
        generated={"gcs_config.h": config_header(model_id, token, variables)},
        resources=resources,
        extra_files=extra,
    )
