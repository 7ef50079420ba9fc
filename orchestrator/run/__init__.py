"""One scenario -> one run folder, for every backend (manifest, data, checkpoints, signals, figures).

Modules: ``runner`` (:func:`run_scenario`, the one lifecycle), ``backends`` (co-simulation and
native), ``folder`` (manifest and data files), ``outdir`` (the output-folder policy, locks, the
temporary sibling), ``resume`` (a killed run's resume file and its checks), ``contact`` (the
dampers' contact limit during a run), ``signals``, ``scratch``
(the FMUs' unpack folders), ``provenance``.
"""

import sys
import types
from typing import Any

from gearcosim.run.backends import Backend, CosimBackend, NativeBackend, build_units, make_backend
from gearcosim.run.contact import ContactLimit, ContactWatch
from gearcosim.run.data import MasterSteps, RunData
from gearcosim.run.folder import RunFolder, read_manifest
from gearcosim.run.outdir import (
    FolderLock,
    RunFolderError,
    claim_run_folder,
    default_run_folder,
    describe_os_error,
    folder_lock,
    safe_name,
)
from gearcosim.run.provenance import environment, git_revision, now
from gearcosim.run.resume import ResumeError
from gearcosim.run.runner import RunOutcome, resume_run, run_scenario
from gearcosim.run.signals import RunInterrupted, StopFlag, interruptible

__all__ = [
    "Backend",
    "ContactLimit",
    "ContactWatch",
    "CosimBackend",
    "FolderLock",
    "MasterSteps",
    "NativeBackend",
    "ResumeError",
    "RunData",
    "RunFolder",
    "RunFolderError",
    "RunInterrupted",
    "RunOutcome",
    "StopFlag",
    "build_units",
    "claim_run_folder",
    "default_run_folder",
    "describe_os_error",
    "environment",
    "folder_lock",
    "git_revision",
    "interruptible",
    "make_backend",
    "now",
    "read_manifest",
    "resume_run",
    "run_scenario",
    "safe_name",
]


class _CallableRunModule(types.ModuleType):
    """``gearcosim.run`` is both this package and the API's :func:`gearcosim.api.run`: importing the
    package binds its name on ``gearcosim`` (over the root's lazy ``run``), so the package calls
    through to the function, ``gearcosim.run(path, ...)`` working whichever was reached first. The
    function is found through the root's table of lazy names (``gearcosim.__getattr__``), as
    ``gearcosim.run`` is before this package is imported: this layer does not import the API above it."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        import gearcosim

        return gearcosim.__getattr__("run")(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableRunModule
