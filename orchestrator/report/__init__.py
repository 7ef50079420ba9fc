"""The study report: the source's claims beside our measured results (``report.md``)."""

from gearcosim.report.claims import Claim, study_claims
from gearcosim.report.damper_claims import damper_claims, damper_figures
from gearcosim.report.study import run_study
from gearcosim.report.topologies import case_modes, read_report_claims, write_topology_report
from gearcosim.report.writer import sensitivity_table, write_report

__all__ = [
    "Claim",
    "case_modes",
    "damper_claims",
    "damper_figures",
    "read_report_claims",
    "run_study",
    "sensitivity_table",
    "study_claims",
    "write_report",
    "write_topology_report",
]
