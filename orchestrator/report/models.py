"""Several studies' verdicts on the source's claims side by side (``models.md``).

:func:`write_model_report` reads the verdict table of each study's ``report.md`` (the boss-thickness
study with one damper model in one support topology: the kinematic or the elastic ring, parallel or
series) and lays them out claim by claim: the source's claim, then per study our result and its verdict.
The studies' own reports say how each was computed; this page only compares.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from gearcosim.report.topologies import read_report_claims

__all__ = ["write_model_report"]


def write_model_report(
    reports: Sequence[tuple[str, str | Path]], out: str | Path, title: str = "The source's claims by model"
) -> Path:
    """Write the side-by-side verdict table of ``reports`` to ``out``; returns its path.

    Parameters
    ----------
    reports : sequence of (label, path)
        Each study's label (a column heading, e.g. ``"elastic, series"``) and its ``report.md``.
    out : path
        The markdown file to write.
    title : str
        The page's heading.

    Raises
    ------
    ValueError
        Fewer than two reports, a report without a verdict table, or reports with different claims
        (not the same study).
    """
    if len(reports) < 2:
        raise ValueError(f"need at least two reports to compare, got {len(reports)}")
    claims = {label: read_report_claims(path) for label, path in reports}
    first_label, first = next(iter(claims.items()))
    for label, rows in claims.items():
        if [c.claim for c in rows] != [c.claim for c in first]:
            raise ValueError(
                f"{dict(reports)[label]}: its claims differ from those of {dict(reports)[first_label]} "
                "(not the same study)"
            )
    labels = [label for label, _ in reports]
    lines = [f"# {title}", ""]
    lines += [f"- {label}: `{path}`" for label, path in reports]
    lines += ["", "Verdict counts: " + "; ".join(f"{lb}: {_count(claims[lb])}" for lb in labels) + ".", ""]
    lines.append("| # | source claim | " + " | ".join(labels) + " |")
    lines.append("|---|---|" + "---|" * len(labels))
    for i, row in enumerate(first):
        cells = [f"{_cell(claims[lb][i].ours)} (**{claims[lb][i].verdict}**)" for lb in labels]
        lines.append(f"| {i + 1} | {_cell(row.claim)} | " + " | ".join(cells) + " |")
    out = Path(out)
    out.write_text("\n".join(lines) + "\n")
    return out


def _cell(text: str) -> str:
    """A table cell's text with its bars escaped (a result may read ``|F|(0.9)``)."""
    return text.replace("|", "\\|")


def _count(rows) -> str:
    counts: dict[str, int] = {}
    for c in rows:
        counts[c.verdict] = counts.get(c.verdict, 0) + 1
    return ", ".join(f"{n} {k}" for k, n in counts.items())
