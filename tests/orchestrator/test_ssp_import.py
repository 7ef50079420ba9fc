"""SSP import (docs/ssp.md): an SSP system runs as the scenario import-ssp writes, with every type of
parameter binding, nested systems and units; what cannot be represented is refused by the file, the
element and the reason, all at once; hostile files are refused before anything is read or written;
our own export round-trips to the same numbers as the TOML scenario."""

from __future__ import annotations

import shutil
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from gearcosim.cli import main as cli_main
from gearcosim.run import run_scenario
from gearcosim.scenario import ScenarioError, load_scenario
from gearcosim.scenario.load import scenario_from_text
from gearcosim.ssp import load_ssp, read_ssp
from gearcosim.ssp.safe_xml import parse_xml
from gearcosim.ssp.ssd import UnitDef
from gearcosim.ssp.translate import fmu_units, scenario_data, toml_text

REPO = Path(__file__).resolve().parents[2]
HEAD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription name="{name}" version="1.0"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
"""
EXPERIMENT = """
  <ssd:DefaultExperiment startTime="0" stopTime="2">
    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">
      <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.25"/></osp:Algorithm>
    </ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
"""
UNITS = """
  <ssd:Units>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
    <ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>
    <ssc:Unit name="N"><ssc:BaseUnit kg="1" m="1" s="-2"/></ssc:Unit>
    <ssc:Unit name="newton"><ssc:BaseUnit kg="1" m="1" s="-2"/></ssc:Unit>
  </ssd:Units>
"""
TYPED = (
    HEAD
    + """  <ssd:System name="top" description="two typed units">
    <ssd:Elements>
      <ssd:Component name="a" source="types.fmu">
        <ssd:Connectors>
          <ssd:Connector name="gain" kind="parameter"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="N"/></ssd:Connector>
          <ssd:Connector name="ksum" kind="output"><ssc:Integer/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding><ssd:ParameterValues>
            <ssv:ParameterSet version="1.0" name="inline"><ssv:Parameters>
              <ssv:Parameter name="gain"><ssv:Real value="250" unit="mm"/></ssv:Parameter>
              <ssv:Parameter name="n0"><ssv:Integer value="7"/></ssv:Parameter>
              <ssv:Parameter name="direction"><ssv:Enumeration value="down"/></ssv:Parameter>
              <ssv:Parameter name="enabled"><ssv:Boolean value="true"/></ssv:Parameter>
              <ssv:Parameter name="label"><ssv:String value="from ssp"/></ssv:Parameter>
              <ssv:Parameter name="u"><ssv:Real value="2"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet>
          </ssd:ParameterValues></ssd:ParameterBinding>
          <ssd:ParameterBinding source="values/a.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="types.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="newton"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="ksum" endElement="b" endConnector="k"/>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u">
        <ssc:LinearTransformation factor="2" offset="1"/>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
"""
    + UNITS
    + EXPERIMENT
    + "</ssd:SystemStructureDescription>\n"
)
SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="later" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="n0"><ssv:Integer value="9"/></ssv:Parameter>
    <ssv:Parameter name="s"><ssv:String value="x"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def _package(tmp: Path, types_fmu: Path, ssd: str, files: dict[str, str] | None = None) -> Path:
    """``tmp/system.ssd`` with the types FMU beside it as ``types.fmu`` (and other files)."""
    tmp.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(types_fmu, tmp / "types.fmu")
    for name, text in {"values/a.ssv": SSV, **(files or {})}.items():
        (tmp / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp / name).write_text(text)
    (tmp / "system.ssd").write_text(ssd)
    return tmp / "system.ssd"


def _zip(folder: Path, out: Path) -> Path:
    with zipfile.ZipFile(out, "w") as z:
        for p in sorted(folder.rglob("*")):
            if p.is_file():
                z.write(
                    p, "SystemStructure.ssd" if p.name == "system.ssd" else p.relative_to(folder).as_posix()
                )
    return out


def _refused(path: Path, overrides=()) -> list[tuple[str, str]]:
    with pytest.raises(ScenarioError) as err:
        load_ssp(path, overrides)
    assert str(path) in str(err.value)
    return err.value.issues


@pytest.mark.fmu
def test_bindings_of_every_type_units_and_ssv_files_become_the_scenario(types_fmu, tmp_path):
    ssd = _package(tmp_path / "pkg", types_fmu, TYPED.format(name="typed"))
    for path in (ssd, _zip(tmp_path / "pkg", tmp_path / "typed.ssp")):
        s = load_ssp(path)
        a, b = s.units["a"], s.units["b"]
        # 250 mm into the connector's m; the .ssv binding after the inline one wins (n0); enumeration by name
        assert a.fmi_parameters == {
            "gain": 0.25,
            "n0": 9,
            "direction": 2,
            "enabled": True,
            "label": "from ssp",
        }
        # inputs: bound (u, s), else the FMU's start values (FMI: an input nobody sets keeps its start)
        assert a.inputs == {"u": 2.0, "s": "x", "k": 0, "b": False}
        assert b.fmi_parameters == {} and b.inputs == {"b": False, "s": ""}
        assert [(c.source, c.target) for c in s.connections] == [("a.ksum", "b.k"), ("a.y", "b.u")]
        assert (s.connections[1].factor, s.connections[1].offset) == (2.0, 1.0)  # N and newton: one unit
        assert (s.start, s.stop, s.step, s.n_steps, s.name, s.description) == (
            0,
            2,
            0.25,
            8,
            "typed",
            "two typed units",
        )


@pytest.mark.fmu
def test_the_imported_scenario_runs_as_the_ssp_file(types_fmu, tmp_path, capsys):
    ssd = _package(tmp_path / "pkg", types_fmu, TYPED.format(name="typed"))
    assert cli_main(["import-ssp", str(ssd), "--out", str(tmp_path / "imp")]) == 0
    toml = Path(capsys.readouterr().out.strip())
    assert toml == tmp_path / "imp" / "typed.toml" and (tmp_path / "imp" / "fmus" / "types.fmu").is_file()
    text = toml.read_text()
    assert 'fmu = "fmus/types.fmu"' in text and "gain = 0.25" in text and "direction = 2" in text
    assert cli_main(["import-ssp", str(ssd), "--out", str(tmp_path / "imp")]) == 2  # not empty
    assert "not empty" in capsys.readouterr().err
    runs = {}
    for key, path in (("ssd", ssd), ("toml", toml)):
        sc = load_ssp(path) if key == "ssd" else load_scenario(path)
        runs[key] = run_scenario(sc, tmp_path / f"run_{key}", progress=False, figures=False)
        assert runs[key].status == "complete"
    assert runs["ssd"].names == runs["toml"].names
    assert (tmp_path / "run_ssd" / "timeseries.csv").read_text() == (
        tmp_path / "run_toml" / "timeseries.csv"
    ).read_text()
    # the run's manifest keeps the scenario as TOML text, which --resume validates again
    kept = scenario_from_text(ssd, load_ssp(ssd).text)
    assert {n: u.fmi_parameters for n, u in kept.units.items()} == {
        n: u.fmi_parameters for n, u in load_scenario(toml).units.items()
    }
    # --set works as for TOML: time, master, unit parameters
    s = load_ssp(ssd, ["time.stop=1.0", "master.mode=explicit", "a.n0=3"])
    assert (s.stop, s.master.mode, s.units["a"].fmi_parameters["n0"]) == (1.0, "explicit", 3)


NESTED = (
    HEAD
    + """  <ssd:System name="top">
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="top"><ssv:Parameters>
        <ssv:Parameter name="a.n0"><ssv:Integer value="5"/></ssv:Parameter>
        <ssv:Parameter name="sub.c.label"><ssv:String value="deep"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="a" source="types.fmu"/>
      <ssd:System name="sub">
        <ssd:Connectors>
          <ssd:Connector name="kin" kind="input"><ssc:Integer/></ssd:Connector>
          <ssd:Connector name="kout" kind="output"><ssc:Integer/></ssd:Connector>
          <ssd:Connector name="yin" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding prefix="c." source="values/a.ssv"/>
        </ssd:ParameterBindings>
        <ssd:Elements><ssd:Component name="c" source="types.fmu"/></ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="kin" endElement="c" endConnector="k"/>
          <ssd:Connection startElement="c" startConnector="ksum" endConnector="kout"/>
          <ssd:Connection startConnector="yin" endElement="c" endConnector="u">
            <ssc:LinearTransformation factor="3"/>
          </ssd:Connection>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="ksum" endElement="sub" endConnector="kin"/>
      <ssd:Connection startElement="sub" startConnector="kout" endElement="a" endConnector="k"/>
      <ssd:Connection startElement="a" startConnector="y" endElement="sub" endConnector="yin">
        <ssc:LinearTransformation factor="2" offset="1"/>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
"""
    + EXPERIMENT
    + "</ssd:SystemStructureDescription>\n"
)


@pytest.mark.fmu
def test_a_nested_system_is_flattened_through_its_connectors(types_fmu, tmp_path):
    s = load_ssp(_package(tmp_path, types_fmu, NESTED.format(name="nested")))
    assert s.order == ["a", "sub_c"]
    assert [(c.source, c.target) for c in s.connections] == [
        ("a.ksum", "sub_c.k"),
        ("a.y", "sub_c.u"),
        ("sub_c.ksum", "a.k"),
    ]
    assert (s.connections[1].factor, s.connections[1].offset) == (6.0, 3.0)  # 3 (2 y + 1), composed
    # system bindings reach components by their dotted names (and a binding prefix)
    assert s.units["a"].fmi_parameters == {"n0": 5}
    assert (
        s.units["sub_c"].fmi_parameters == {"n0": 9, "label": "deep"} and s.units["sub_c"].inputs["s"] == "x"
    )
    bad = NESTED.format(name="nested").replace('name="a.n0"', 'name="zz.n0"')
    ((element, reason),) = _refused(_package(tmp_path / "bad", types_fmu, bad))
    assert element == "ssd:System 'top': ssv:ParameterSet 'top': ssv:Parameter 'zz.n0'"
    assert "components here: a, sub.c" in reason


def _fake_fmu(path: Path, version: str, body: str = "") -> None:
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(
            "modelDescription.xml",
            f'<fmiModelDescription fmiVersion="{version}" modelName="x" instantiationToken="t">{body}'
            "</fmiModelDescription>",
        )


#: An FMI 3.0 model description with model exchange only (refused by name; FMI 3.0 co-simulation runs).
ME_ONLY = '<ModelExchange modelIdentifier="x"/><ModelVariables/><ModelStructure/>'

REFUSED = (
    HEAD
    + """  <ssd:System name="top">
    <ssd:Elements>
      <ssd:Component name="old" source="old.fmu"/>
      <ssd:Component name="new" source="new.fmu"/>
      <ssd:Component name="inner" type="application/x-ssp-definition" source="inner.ssd"/>
      <ssd:SignalDictionaryReference name="dict" dictionary="d"/>
      <ssd:Component name="a" source="types.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="mm"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="values/a.ssv">
            <ssd:ParameterMapping source="m.ssm"/>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="types.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="nope" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="bad"><ssv:Parameters>
            <ssv:Parameter name="gaim"><ssv:Real value="1"/></ssv:Parameter>
            <ssv:Parameter name="k"><ssv:Integer value="1"/></ssv:Parameter>
            <ssv:Parameter name="counter"><ssv:Integer value="1"/></ssv:Parameter>
            <ssv:Parameter name="n0"><ssv:Real value="1.5"/></ssv:Parameter>
            <ssv:Parameter name="direction"><ssv:Enumeration value="sideways"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
        <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">
          <osp:StepSizeHint value="0.5"/>
        </ssc:Annotation></ssd:Annotations>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="ksum" endElement="b" endConnector="k">
        <ssc:LinearTransformation factor="1.3" offset="50"/>
      </ssd:Connection>
      <ssd:Connection startElement="a" startConnector="even" endElement="b" endConnector="b">
        <ssc:BooleanMappingTransformation>
          <ssc:MapEntry source="true" target="false"/>
        </ssc:BooleanMappingTransformation>
      </ssd:Connection>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
"""
    + UNITS
    + EXPERIMENT
    + "</ssd:SystemStructureDescription>\n"
)


@pytest.mark.fmu
def test_what_cannot_be_represented_is_refused_by_element_all_at_once(types_fmu, tmp_path):
    ssd = _package(tmp_path, types_fmu, REFUSED.format(name="refused"))
    _fake_fmu(tmp_path / "old.fmu", "1.0")
    _fake_fmu(tmp_path / "new.fmu", "3.0", ME_ONLY)
    issues = _refused(ssd)
    text = "\n".join(f"{e}: {r}" for e, r in issues)
    for want in (
        "component 'old': old.fmu is an FMI 1.0 FMU: only FMI 2.0 and 3.0 co-simulation FMUs run here",
        "new.fmu: FMI 3.0 FMU without <CoSimulation> (it offers model exchange): only co-simulation FMUs",
        "component 'inner': type 'application/x-ssp-definition' is not supported",
        "ssd:SignalDictionaryReference 'dict' in ssd:System 'top': not supported",
        "component 'a': ssd:ParameterBinding 1: ssd:ParameterMapping is not supported",
        "component 'b': connector 'nope': no variable of that name in types.fmu",
        "ssv:Parameter 'gaim': no variable 'gaim' in types.fmu (its parameters: gain, n0, direction, "
        "enabled, label)",
        "ssv:Parameter 'k': a start value of 'k', an input fed by a connection",
        "ssv:Parameter 'counter': 'counter' is an Integer output: a binding may set parameters and inputs",
        "ssv:Parameter 'n0': an ssv:Real value for 'n0', which is Integer: give ssv:Integer",
        "ssv:Parameter 'direction': 'sideways' is no item of 'direction' (items: up, down)",
        "component 'b': osp:StepSizeHint 0.5 s: the master steps every unit with one communication step "
        "(0.25 s)",
        "ssd:Connection a.ksum -> b.k: transforms into 'k', which is Integer: only Real inputs take a linear "
        "transformation",
        "ssd:Connection a.even -> b.b: ssc:BooleanMappingTransformation is not supported",
    ):
        assert want in text, f"{want}\nnot in:\n{text}"
    assert "a.y -> b.u" not in text  # mm to m: a unit conversion, the connection's linear transformation
    system, fmus, _, bad = read_ssp(ssd)
    assert scenario_data(system, fmus, bad)["coupling"]["linear"] == {"b.u": {"factor": 0.001, "offset": 0.0}}
    assert cli_main(["validate", str(ssd)]) == 2


def test_hostile_or_broken_files_are_refused_before_anything_is_written(tmp_path, monkeypatch):
    monkeypatch.setenv("GEARCOSIM_CACHE", str(tmp_path / "cache"))
    bomb = (
        '<?xml version="1.0"?><!DOCTYPE a [<!ENTITY x "xx"><!ENTITY y "&x;&x;&x;&x;">]>'
        '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'version="1.0" name="&y;"/>'
    )
    (tmp_path / "bomb.ssd").write_text(bomb)
    ((_, r),) = _refused(tmp_path / "bomb.ssd")
    assert "declares a DTD" in r
    evil = tmp_path / "evil.ssp"
    with zipfile.ZipFile(evil, "w") as z:
        z.writestr("SystemStructure.ssd", "<x/>")
        z.writestr("../escaped.txt", "x")
    ((_, r),) = _refused(evil)
    assert "entry '../escaped.txt' has an absolute path, a drive, a backslash or a '..' part" in r
    assert not (tmp_path / "escaped.txt").exists() and not (tmp_path / "cache").exists()
    (tmp_path / "text.ssp").write_text("not a zip")
    assert "not an SSP file (a zip archive)" in _refused(tmp_path / "text.ssp")[0][1]
    other = tmp_path / "other.ssp"
    with zipfile.ZipFile(other, "w") as z:
        z.writestr("sub/Other.ssd", "<x/>")
    assert (
        "no SystemStructure.ssd at the top of the archive (.ssd files in it: sub/Other.ssd)"
        in _refused(other)[0][1]
    )
    (tmp_path / "broken.ssd").write_text("<ssd:x")
    assert "not well-formed XML" in _refused(tmp_path / "broken.ssd")[0][1]


@pytest.mark.fmu
def test_a_file_without_stop_time_or_step_says_which_set_gives_them(types_fmu, tmp_path):
    text = TYPED.format(name="typed").replace(EXPERIMENT, "")
    ssd = _package(tmp_path, types_fmu, text)
    (e1, stop), (e2, step) = _refused(ssd)
    assert e1 == e2 == "ssd:DefaultExperiment"
    assert "gives no stopTime" in stop and "--set time.stop=SECONDS" in stop
    assert "gives no a step" not in step and "--set time.step=SECONDS" in step
    s = load_ssp(ssd, ["time.stop=1", "time.step=0.5"])
    assert (s.stop, s.step, s.n_steps) == (1, 0.5, 2)


GEAR_SIGNALS = ["gear.x_p", "gear.y_p", "gear.x_g", "gear.y_g", "gear.mesh_force"]


@pytest.mark.fmu
@pytest.mark.slow
def test_our_export_round_trips_to_the_toml_run(tmp_path, capsys):
    quick = str(REPO / "scenarios" / "quickstart.toml")
    ssp = tmp_path / "q.ssp"
    assert cli_main(["export-ssp", quick, "--set", "time.n_mesh_periods=10", "--out", str(ssp)]) == 0
    run = ["run", str(ssp), "--backend", "fmu", "--out", str(tmp_path / "r"), "--no-progress", "--no-figures"]
    assert cli_main(run) == 0
    toml = load_scenario(quick, ["time.n_mesh_periods=10"], backend="fmu")
    # what only our master uses came back through our annotation
    back = load_ssp(ssp, check_units=False)
    assert back.master == toml.master and back.master.atol_force == 1e-3  # not the default 1e-6
    assert (back.order, back.outputs, back.record_every) == (toml.order, toml.outputs, toml.record_every)
    assert (back.start, back.stop, back.step) == (toml.start, toml.stop, toml.step)  # bit for bit
    assert {n: u.memoryless for n, u in back.units.items()} == {
        n: u.memoryless for n, u in toml.units.items()
    }
    assert {n: u.fmi_parameters for n, u in back.units.items()} == {
        n: u.fmi_parameters for n, u in toml.units.items()
    }
    ref = run_scenario(toml, tmp_path / "t", progress=False, figures=False)
    with xr.open_dataset(tmp_path / "r" / "timeseries.nc") as got:
        for name in GEAR_SIGNALS:
            want = ref.arrays["values"][:, ref.names.index(name)]
            assert got[name].shape == want.shape
            assert np.max(np.abs(got[name].values - want)) <= 1e-6 * np.max(np.abs(want)), name


def test_the_scenario_text_reads_back_as_the_data():
    data = {
        "scenario": {"name": 'a "quoted" name\twith\nbreaks \x7f and ü', "backend": "fmu"},
        "time": {"start": -0.0, "stop": 1e16, "step": 5e-324},
        "units": {
            "crane one": {
                "fmu": "/x/y.fmu",
                "parameters": {"Spring_Joint.k": 0.005, "p_Crane.e[1]": 2, "on": True, "s": "\\"},
                "inputs": {"u": -1.5},
            }
        },
        "coupling": {
            "connections": ["crane one.y -> b.u", "a.b -> c.d", "e.f -> g.h", "i.j -> k.l"],
            "linear": {"b.u": {"factor": 2.0, "offset": -1.0}},
        },
    }
    assert tomllib.loads(toml_text(data, "a header\nof two lines")) == data


def test_the_units_an_fmu_defines_are_read_as_the_ssd_units():
    md = (
        b'<fmiModelDescription fmiVersion="2.0"><UnitDefinitions>'
        b'<Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>'
        b'<Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>'
        b'<Unit name="bad"><BaseUnit m="x"/></Unit>'
        b"</UnitDefinitions></fmiModelDescription>"
    )
    units = fmu_units(parse_xml(md, "md"))
    assert units == {
        "mm": UnitDef((0, 1, 0, 0, 0, 0, 0, 0), 0.001, 0.0),
        "degC": UnitDef((0, 0, 0, 0, 1, 0, 0, 0), 1.0, 273.15),
    }
