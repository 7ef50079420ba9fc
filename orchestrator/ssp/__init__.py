"""SSP import: an SSP 1.0 system (``.ssp``, or ``.ssd`` with its files beside it) as a scenario.

Modules: ``safe_xml`` (XML parsed with entities and DTDs refused; the namespaces), ``ssd`` (the
system structure read into a flat system: components, links, parameter bindings, experiment, our and
OSP annotations), ``translate`` (the flat system -> scenario data and TOML text), ``load``
(:func:`load_ssp`: the file -> a validated :class:`gearcosim.scenario.Scenario`; :func:`import_ssp`:
an editable TOML scenario and its FMUs). docs/ssp.md says what is read and what is refused.
"""

from gearcosim.ssp.load import SSP_SUFFIXES, import_ssp, load_ssp, read_ssp

__all__ = ["SSP_SUFFIXES", "import_ssp", "load_ssp", "read_ssp"]
