"""The scenario checks of a built-in damper with the elastic ring (the damper units' default ring,
docs/ersfd.md "Elastic ring"): it has state, runs its exact model on the 2pi film, and reads its
journal motion at the step's end where another unit sets it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from gearcosim.cosim.master import Connection
from gearcosim.scenario.model import UnitSpec


def elastic_ring_problems(spec: UnitSpec, memoryless: Any) -> list[tuple[str, str]]:
    """The problems of a unit with the elastic ring, as (key path, reason); sets ``spec.memoryless``.

    The ring has state: the unit takes part in the rollback of the block iteration (``memoryless``
    false, its default there; true is refused). It runs its exact model on the 2pi film (the elastic
    ring has no surrogate and takes the 2pi film only). The ring is the elastic one where the scenario
    says so or leaves the default; ``ring = "elastic"`` with the plain SFD is refused (it has no ring).

    Parameters
    ----------
    spec : UnitSpec
        The unit, its parameters converted (``fmi_parameters``) and its interface read.
    memoryless : Any
        The scenario's ``memoryless`` key as written (None when absent).
    """
    key = f"units.{spec.name}"
    problems: list[tuple[str, str]] = []
    if spec.parameters.get("ring") == "elastic" and spec.value("model") == "flsfd":
        problems.append(
            (f"{key}.parameters.ring", "'elastic' applies to model 'ersfd' (the plain SFD: no ring)")
        )
    if not spec.elastic_ring:
        return problems
    if memoryless is True:
        problems.append(
            (
                f"{key}.memoryless",
                "true, but ring = 'elastic' has state (the ring's deflection and velocity): the block "
                "iteration must save and restore it; remove the key or set memoryless = false",
            )
        )
    spec.memoryless = False
    for name, allowed, why in (
        ("backend", ("full", "auto"), "the elastic ring has no surrogate (its exact model runs)"),
        ("film", ("2pi",), "the elastic ring takes the uncavitated film only (docs/ersfd.md)"),
    ):
        value = spec.value(name)
        if value not in allowed:
            problems.append(
                (
                    f"{key}.parameters.{name}",
                    f"{value!r} with ring = 'elastic': {why}; allowed: "
                    + " | ".join(repr(a) for a in allowed),
                )
            )
    return problems


def elastic_ring_timing(units: Mapping[str, UnitSpec], connections: Sequence[Connection]) -> None:
    """A built-in damper with the elastic ring whose journal motion comes from another unit reads it
    as this master sets it, the values at the step's end (``ring_inputs_at_step_end = true``, unless
    the scenario says otherwise): the ring then follows the journal's cubic over the step instead of
    a step behind. Fed from input tables (set at the step's start) it keeps the FMI 2.0 reading."""
    fed = {c.target for c in connections}
    for name, spec in units.items():
        if spec.elastic_ring and any(f"{name}.{v}" in fed for v in ("x", "y", "vx", "vy")):
            spec.fmi_parameters.setdefault("ring_inputs_at_step_end", True)
