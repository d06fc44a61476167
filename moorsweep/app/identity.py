"""The app-layer part of a job's code identity (issue 22 item 13).

``moorsweep.source_hash`` covers the solver (``moorsweep/core``, and ``moorsweep/cfd`` for a CFD
job).  The numbers of a job also depend on app code: ``app/config.py`` turns a case into the
solver's parameters (the slice mass, the coefficient sets, the automatic time step), ``app/jobs.py``
runs the solver (``app/checkpoints.py``: which checkpoint it resumes from) and reduces its output
to the row and the products, ``app/workspace.py`` writes them (NaN as null, the parquet schema),
``errors.py`` the failure reasons, ``app/registry.py`` which provider a ``hydro.model`` name runs
(``seam.py``: the protocol it follows), ``app/data/*.json`` the named coefficient sets it reads.
:func:`app_hash` is the hash of those files; a job's status
records it (``app_hash``) and a job made by other app code is stale like one made by another solver.

:data:`NOT_NUMBERS` lists the moorsweep modules a job imports that are not in the hash, each with
why it cannot change a job's numbers; ``tests/test_hardening.py`` checks that a job imports no
other moorsweep module outside ``core``/``cfd``.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent  # moorsweep/
APP_MODULES = (
    "app/checkpoints.py", "app/config.py", "app/identity.py", "app/jobs.py", "app/registry.py", "app/workspace.py",
    "errors.py", "seam.py",
    # package data that config.py turns into parameters: the named coefficient sets
    "app/data/coefficient_sets.json", "app/data/sync_cfd24.json",
)
NOT_NUMBERS = {
    "__init__.py": "the version (recorded on its own, moorsweep_version), the numba cache folder and the "
                   "solver hash itself",
    "app/limits.py": "input limits: refuse a case before it runs, never change one that runs",
    "app/interrupts.py": "SIGINT/SIGTERM taken between steps: stops a run, never changes what a step computes",
}

_CACHE: dict[Path, str] = {}


def app_hash(package: Path | None = None) -> str:
    """16 hex digits of the sha256 of :data:`APP_MODULES` (names and contents) under ``package``
    (default: this installation's ``moorsweep/``)."""
    root = PACKAGE if package is None else Path(package)
    if root not in _CACHE:
        h = hashlib.sha256()
        for name in APP_MODULES:
            h.update(name.encode() + b"\0" + (root / name).read_bytes() + b"\0")
        _CACHE[root] = h.hexdigest()[:16]
    return _CACHE[root]
