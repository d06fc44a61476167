"""Imported by the worker server of a parallel command-line run (:mod:`moorsweep.app.workers`)
before it forks any loky worker: what every fast-model job imports, and its compiled kernels
loaded from the numba cache, so that a forked worker starts its first job at once.

Importing it has that effect and no other; it compiles nothing (the server is only started with
a warm cache, and :func:`~moorsweep.app.launch.warm_up` is not called when the cache went cold
meanwhile).  A failure here only costs speed: multiprocessing ignores a preload ``ImportError``
and each worker then imports what its first job needs, as a loky worker does.

Last, it freezes the garbage collector's view of all that (:func:`gc.freeze`, as the Python
documentation advises before a fork without exec): a forked worker's collections then skip the
preloaded objects, and do not write to their pages (shared with the server until written).  loky
runs a full ``gc.collect()`` in every worker once a second when psutil is missing (its memory
check, ``joblib.externals.loky.process_executor``); over this heap (190 000 objects) each took
0.15-0.18 s on the 2-core machine: 1.7-2.8 s of each worker's 20 s on the 100-case regime map of a
fresh install without psutil, 4.3-5 s of the run with one core idle (docs/performance.md).
"""

import gc

import pandas  # noqa: F401 - pyarrow imports it on its first array conversion (0.25 s)
import pyarrow.parquet  # noqa: F401
import scipy.signal  # noqa: F401 - the metrics' periodogram and peaks (0.7 s)

from moorsweep.app import jobs  # noqa: F401 - the job runner and the solver it imports
from moorsweep.app.launch import _run_job, cache_is_warm, warm_up  # noqa: F401 - what a task unpickles

if cache_is_warm():
    warm_up()  # a tiny run: loads the kernels (and the lazy imports of a first run)

gc.freeze()  # last: everything imported and loaded above moves to the permanent generation
