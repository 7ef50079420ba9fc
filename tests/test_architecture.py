"""The layout rules of the `gearcosim` package (docs/architecture.md), checked on the source.

- imports run one way: no cycle between modules, counting the imports inside functions, and every
  package imports only the packages below it in :data:`LAYERS`;
- no library module imports the command line;
- the physics packages (``ersfd``, ``gearpair``) import neither each other, nor `gearcosim`, nor any
  FMI layer (pythonfmu, fmpy, the slaves' shared modules), and have no import cycle; the FMU slaves
  and their shared modules (``fmus/common``) do not import `gearcosim`;
- no module of any package (``orchestrator/``, ``fmus/``, ``benchmarks/``) and no C source or header
  (``.c``, ``.h`` under ``fmus/``) is over 700 lines, and no function outside the numba kernels is over
  80 lines or takes more than 8 positional parameters;
- every design citation (``docs/design.md section N``) names a section that exists.
"""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PKG = REPO / "orchestrator"

#: Top-level parts of `gearcosim`, highest first: each may import only the parts after it.
LAYERS = (
    ("cli", "commands", "api"),
    ("report",),
    ("study",),
    ("run", "export", "ssp"),
    ("plots",),
    ("scenario",),
    ("native",),
    ("cosim",),
    ("analysis",),
    ("builtin",),
    ("files", "netcdf", "damper_orbits", "intervals", "status", "__init__"),
)


def _modules() -> dict[str, Path]:
    out = {}
    for p in PKG.rglob("*.py"):
        parts = list(p.relative_to(PKG).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(["gearcosim", *parts])] = p
    return out


def _imports(mods: dict[str, Path]) -> list[tuple[str, str, int]]:
    """(importer, imported module of gearcosim, line) for every import, at any depth."""
    edges = []
    for name, path in mods.items():
        base = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                mod = (
                    ".".join(base[: len(base) - node.level + 1] + ([node.module] if node.module else []))
                    if node.level
                    else node.module or ""
                )
                targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in mods else mod for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            edges += [(name, t, node.lineno) for t in targets if t in mods and t != name]
    return edges


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _rank(part: str) -> int:
    return next(i for i, layer in enumerate(LAYERS) if part in layer)


def test_every_part_has_a_layer():
    parts = {_part(m) for m in _modules()}
    assert all(any(p in layer for layer in LAYERS) for p in parts), parts


def test_no_import_cycle_counting_imports_inside_functions():
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for a, b, _ in _imports(mods):
        graph[a].add(b)
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> None:
        state[v] = 1
        stack.append(v)
        for w in graph[v]:
            if state.get(w) == 1:
                cycle = [*stack[stack.index(w) :], w]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if w not in state:
                visit(w)
        stack.pop()
        state[v] = 2

    for m in mods:
        if m not in state:
            visit(m)


def test_imports_point_down_the_layers():
    bad = []
    for a, b, line in _imports(_modules()):
        pa, pb = _part(a), _part(b)
        if pa != pb and pb != "__init__" and _rank(pb) <= _rank(pa):
            bad.append(f"{a}:{line} imports {b} ({pa} may not import {pb})")
    assert not bad, "\n".join(bad)


def test_no_library_module_imports_the_command_line():
    bad = [
        f"{a}:{line} imports {b}"
        for a, b, line in _imports(_modules())
        if _part(a) not in ("cli", "commands") and _part(b) in ("cli", "commands")
    ]
    assert not bad, "\n".join(bad)


#: The physics packages (name -> folder): kernels without I/O or FMI, bundled alone into their FMUs.
KERNELS = {
    "ersfd": REPO / "fmus" / "ersfd_damper" / "ersfd",
    "gearpair": REPO / "fmus" / "gear_8dof" / "gearpair",
}
#: Top-level modules a physics package may not import (the layers above it and the FMI layer).
NOT_IN_KERNELS = ("gearcosim", "pythonfmu", "fmpy", "gcs_fmi_slave", "gcs_fmu_env", "gcs_fmu_state")
#: The FMU side outside the kernels: the slaves and their shared modules.
SLAVES = [
    REPO / "fmus" / "common" / "gcs_fmi_slave.py",
    REPO / "fmus" / "common" / "gcs_fmu_env.py",
    REPO / "fmus" / "common" / "gcs_fmu_state.py",
    REPO / "fmus" / "ersfd_damper" / "ersfd_damper_slave.py",
    REPO / "fmus" / "gear_8dof" / "gear_8dof_slave.py",
]


def _absolute_imports(path: Path) -> list[tuple[str, int]]:
    """(top-level module, line) of every absolute import of a file, at any depth."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.append((node.module.split(".")[0], node.lineno))
        elif isinstance(node, ast.Import):
            out += [(a.name.split(".")[0], node.lineno) for a in node.names]
    return out


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_the_physics_packages_import_nothing_above_them(kernel):
    others = [k for k in KERNELS if k != kernel]
    bad = [
        f"{p.relative_to(REPO)}:{line} imports {mod}"
        for p in sorted(KERNELS[kernel].glob("*.py"))
        for mod, line in _absolute_imports(p)
        if mod in NOT_IN_KERNELS or mod in others or mod == kernel  # inside: relative imports only
    ]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_no_import_cycle_in_the_physics_packages(kernel):
    folder = KERNELS[kernel]
    mods = {p.stem: p for p in folder.glob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                targets = [node.module] if node.module else [a.name for a in node.names]
                graph[name] |= {t.split(".")[0] for t in targets if t.split(".")[0] in mods} - {name}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                pytest.fail(f"import cycle in {kernel}: " + " -> ".join([*stack[stack.index(w) :], w]))
            if w not in state:
                visit(w)
        stack.pop()
        state[v] = 2

    for m in sorted(mods):
        if m not in state:
            visit(m)


def test_the_fmu_slaves_do_not_import_gearcosim():
    bad = [
        f"{p.relative_to(REPO)}:{line} imports {mod}"
        for p in SLAVES
        for mod, line in _absolute_imports(p)
        if mod in ("gearcosim", "fmpy")
    ]
    assert not bad, "\n".join(bad)


def test_no_module_over_700_lines():
    roots = [PKG, REPO / "fmus", REPO / "benchmarks"]
    files = [p for root in roots for p in root.rglob("*.py")]
    files += [p for pattern in ("*.c", "*.h") for p in (REPO / "fmus").rglob(pattern)]
    # (errors="replace": the FMI 2.0 headers vendored in fmus/pythonfmu_export are Latin-1)
    long = {
        str(p.relative_to(REPO)): n
        for p in files
        if (n := len(p.read_text(errors="replace").splitlines())) > 700
    }
    assert not long, long


#: Longest function body (lines, decorators and docstring included) and most positional parameters
#: (``self`` included) outside compiled kernels; keyword-only parameters are not counted (options).
MAX_FUNCTION_LINES, MAX_POSITIONAL = 80, 8


def _is_compiled(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """A numba kernel (``@numba.njit``, ``@njit(...)``, ``@overload``): its arguments are the data numba
    passes without boxing (arrays and tuples), and splitting its loop would cost speed."""
    return any(re.search(r"\b(njit|jit|overload|vectorize)\b", ast.unparse(d)) for d in fn.decorator_list)


def test_no_function_is_over_80_lines_or_takes_more_than_8_positional_parameters():
    roots = [PKG, REPO / "fmus", REPO / "benchmarks"]
    bad = []
    for root in roots:
        for p in root.rglob("*.py"):
            for fn in ast.walk(ast.parse(p.read_text())):
                if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) or _is_compiled(fn):
                    continue
                lines = fn.end_lineno - fn.lineno + 1  # type: ignore[operator]
                positional = len(fn.args.posonlyargs) + len(fn.args.args)
                if lines > MAX_FUNCTION_LINES or positional > MAX_POSITIONAL:
                    bad.append(
                        f"{p.relative_to(REPO)}:{fn.lineno} {fn.name}: {lines} lines, {positional} positional"
                    )
    assert not bad, "\n".join(bad)


def _tracked_text_files() -> list[Path]:
    out = subprocess.run(["git", "-C", str(REPO), "ls-files"], capture_output=True, text=True, check=True)
    return [
        REPO / f
        for f in out.stdout.split()
        if Path(f).suffix in (".py", ".md", ".toml", ".c", ".txt", ".cfg") or f in ("Makefile",)
    ]


def test_design_citations_resolve_to_sections_of_docs_design():
    design = (REPO / "docs" / "design.md").read_text()
    sections = {int(m) for m in re.findall(r"^## (\d+)\. ", design, flags=re.M)}
    cited = re.compile(r"docs/design\.md sections? (\d+)(?: and (\d+))?")
    bad = []
    for path in _tracked_text_files():
        if not path.exists():
            continue
        text = path.read_text(errors="replace")
        assert "DESIGN." + "md" not in text, f"{path}: cites a file that is not in the repository"
        for m in cited.finditer(text):
            for n in filter(None, m.groups()):
                if int(n) not in sections:
                    bad.append(f"{path.relative_to(REPO)}: {m.group(0)}")
    assert sections == set(range(1, max(sections) + 1)) and not bad, bad
