"""Metadata parity of the three dampers (ErsfdDamper.fmu, the Python FMU; ErsfdDamperStandalone.fmu,
C, FMI 2.0; ErsfdDamperStandalone3.fmu, C, FMI 3.0): the variables they share have the same causality,
variability, unit, start and description, and the DefaultExperiment is the same; every difference is
listed below with its reason, and a difference that goes away fails too (the list stays true)."""

from __future__ import annotations

from typing import Any

import pytest
from fmpy import read_model_description

#: FMI 3.0's type names for FMI 2.0's (the same variable, the version's own spelling).
_FMI3_TYPES = {"Float64": "Real", "Int32": "Integer"}
FIELDS = ("causality", "variability", "type", "unit", "start", "description")

#: Variables one FMU has and another has not: name -> (the FMUs that have it, why).
ONLY_IN = {
    "surrogate_file": (
        {"ErsfdDamper"},
        "a trained surrogate file read at run time: the standalone FMUs pack theirs at build time",
    ),
    "saturated": (
        {"ErsfdDamperStandalone", "ErsfdDamperStandalone3"},
        "contact = saturate clamps in C and says so; the Python damper's clamp is in its log",
    ),
    "time": ({"ErsfdDamperStandalone3"}, "FMI 3.0 requires the independent variable"),
}
#: Fields of a shared variable that differ on purpose: (name, field) -> why.
DIFFERENT = {
    ("model", "description"): "the standalone FMUs refuse flsfd (no surrogate of it) and say so",
    ("backend", "description"): "the standalone FMUs refuse full (no Reynolds solver in C) and say so",
}


def _variables(path) -> dict[str, dict[str, Any]]:
    md = read_model_description(str(path), validate=False)
    out = {}
    for v in md.modelVariables:
        kind = _FMI3_TYPES.get(v.type, v.type)
        start: Any = v.start
        if start is not None and kind in ("Real", "Integer"):
            start = float(start)  # "0" and "0.0" are one start value
        out[v.name] = {
            "causality": v.causality,
            "variability": v.variability,
            "type": kind,
            "unit": v.unit,
            "start": start,
            "description": v.description,
        }
    return out


@pytest.fixture(scope="module")
def tables(sa_fmus) -> dict[str, dict[str, dict[str, Any]]]:
    names = ("ErsfdDamper", "ErsfdDamperStandalone", "ErsfdDamperStandalone3")
    return {n: _variables(sa_fmus[n]) for n in names}


def test_the_three_dampers_differ_only_where_listed(tables):
    everywhere = set.intersection(*(set(t) for t in tables.values()))
    only = {
        name: {fmu for fmu, t in tables.items() if name in t}
        for name in set.union(*(set(t) for t in tables.values())) - everywhere
    }
    assert only == {name: fmus for name, (fmus, _) in ONLY_IN.items()}
    ref = tables["ErsfdDamper"]
    differences = {}
    for fmu, table in tables.items():
        for name in sorted(everywhere):
            for f in FIELDS:
                if table[name][f] != ref[name][f]:
                    differences.setdefault((name, f), {})[fmu] = (ref[name][f], table[name][f])
    unexpected = {k: v for k, v in differences.items() if k not in DIFFERENT}
    assert not unexpected, f"differences not listed in DIFFERENT: {unexpected}"
    assert set(differences) == set(DIFFERENT), "a listed difference is gone: update DIFFERENT"


def test_the_dimensionless_variables_declare_the_unit_1_everywhere(tables):
    for table in tables.values():
        assert table["eps"]["unit"] == table["eps_limit"]["unit"] == "1"


def test_the_default_experiment_is_the_same(sa_fmus):
    des = {n: read_model_description(str(p), validate=False).defaultExperiment for n, p in sa_fmus.items()}
    got = {n: (float(d.startTime), float(d.stopTime), float(d.stepSize)) for n, d in des.items()}
    assert set(got.values()) == {(0.0, 0.01, 1e-5)}, got
