"""XML of SSP files parsed safely, and the namespaces and refusals of the importer.

An SSD or SSV file comes from another tool and may be hostile. It is parsed with :mod:`lxml` with
entity expansion, DTD loading and network access off, and any document that declares a DTD
(``<!DOCTYPE``: the vehicle of entity bombs and external entities; SSP files never need one) is
refused before its content is read. Huge text nodes and deep trees stay refused (lxml's default
limits).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from lxml import etree

__all__ = ["NS", "Refusals", "SspRefused", "local", "parse_xml", "q"]

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "gcs": "urn:gearcosim:ssp-annotations:1",
}
#: Annotation types the importer reads (others are skipped, as the standard says).
OSP_ANNOTATION = "com.opensimulationplatform"
GCS_ANNOTATION = "org.gearcosim"


def q(prefix: str, tag: str) -> str:
    """The Clark name ``{uri}tag`` of ``prefix:tag``."""
    return f"{{{NS[prefix]}}}{tag}"


def local(el: Any) -> str:
    """``prefix:tag`` of an element for messages (the URI's usual prefix, or the URI itself)."""
    tag = el.tag if isinstance(el.tag, str) else str(el.tag)
    if tag.startswith("{"):
        uri, name = tag[1:].split("}", 1)
        prefix = next((p for p, u in NS.items() if u == uri), None)
        return f"{prefix}:{name}" if prefix else f"{{{uri}}}{name}"
    return tag


class SspRefused(ValueError):
    """An SSP file was refused; ``issues`` lists ``(element, reason)`` and ``path`` names the file."""

    def __init__(self, path: str, issues: list[tuple[str, str]]) -> None:
        self.path = path
        self.issues = list(issues)
        super().__init__(
            f"SSP refused ({len(self.issues)} problem(s)):\n  "
            + "\n  ".join(f"{path}: {e}: {r}" if e else f"{path}: {r}" for e, r in self.issues)
        )


@dataclass
class Refusals:
    """What an import refuses, collected so that every problem is reported at once."""

    issues: list[tuple[str, str]] = field(default_factory=list)

    def add(self, element: str, reason: str) -> None:
        """Refuse ``element`` (``component 'gear'``, ``ssd:Connection gear.x -> d.x``) for ``reason``."""
        if (element, reason) not in self.issues:
            self.issues.append((element, reason))


_PARSER_OPTIONS = dict(
    resolve_entities=False, no_network=True, load_dtd=False, dtd_validation=False, remove_comments=True
)


def parse_xml(data: bytes, where: str) -> Any:
    """The root element of an XML document, parsed safely.

    Parameters
    ----------
    data : bytes
        The document.
    where : str
        Names the document in messages (``q.ssp!SystemStructure.ssd``).

    Raises
    ------
    ValueError
        Not well-formed XML, or a document declaring a DTD (refused: entities are never expanded).
    """
    parser = etree.XMLParser(**_PARSER_OPTIONS)
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise ValueError(f"{where}: not well-formed XML: {exc}") from None
    info = root.getroottree().docinfo
    if info.internalDTD is not None or info.externalDTD is not None or info.doctype:
        raise ValueError(
            f"{where}: declares a DTD (<!DOCTYPE ...>); SSP files need none and DTDs can hide entity "
            "bombs or external entities: refused"
        )
    return root
