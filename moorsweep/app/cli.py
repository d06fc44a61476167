"""The ``moorsweep`` command line (Typer).

Exit codes: 0 all cases ok, 1 some cases failed (the rest finished), 2 bad input or usage,
3 (run) the sweep is locked by another run, 130 / 143 (run) interrupted by SIGINT / SIGTERM.
"""

from __future__ import annotations

import functools
import os
import re
import sys
from pathlib import Path

import typer
from rich.console import Console

from moorsweep.errors import ConfigError

app = typer.Typer(add_completion=True, no_args_is_help=True,
                  help="Mooring design sweeps for a moored ('lurking') AUV: cables + AUV slice + VIV ROM.")
err = Console(stderr=True, highlight=False)
out = Console(highlight=False)

DEFAULT_OUT = Path("results")
_STATE = {"verbosity": 0}  # -1: -q (errors and results only), 0, 1: -v


def _no_bool_metavar() -> None:
    """``--help`` shows no ``<bool>`` after a flag (typer 0.2x prints every option's type)."""
    try:
        from typer.core import TyperOption
    except ImportError:  # pragma: no cover - another typer
        return
    orig = getattr(TyperOption, "display_type_rich", None)
    if orig is None or getattr(orig, "_moorsweep", False):
        return

    def display_type_rich(self, ctx):
        return None if getattr(self, "is_flag", False) else orig(self, ctx)

    display_type_rich._moorsweep = True
    TyperOption.display_type_rich = display_type_rich


_no_bool_metavar()


def _version(value: bool) -> None:
    if value:
        from moorsweep import __version__

        typer.echo(f"moorsweep {__version__}")
        raise typer.Exit()


def _verbosity(quiet: bool, verbose: bool) -> None:
    if quiet and verbose:
        err.print("-q/--quiet and -v/--verbose: give one of them", markup=False)
        raise typer.Exit(2)
    if quiet or verbose:
        _STATE["verbosity"] = -1 if quiet else 1


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Errors and results only: no notes, warnings or "
                               "progress bars."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Also a line per finished job (and its log)."),
) -> None:
    """Mooring design sweeps for a moored ('lurking') AUV: cables + AUV slice + VIV ROM."""
    _STATE["verbosity"] = 0
    _verbosity(quiet, verbose)


_JOB_PREFIX = re.compile(r"job #(\d+) \([^)]*\): ")


def _grouped(lines: list[str]) -> list[str]:
    """One line per distinct problem: the same error of many jobs (a misspelt swept key) is shown
    once, with the count and the first job numbers, not once per job."""
    groups: dict[str, list[str]] = {}
    for ln in lines:
        key = re.sub(r" \(got .*\)$", "", _JOB_PREFIX.sub("", ln))
        groups.setdefault(key, []).append(ln)
    res = []
    for lns in groups.values():
        if len(lns) == 1:
            res.append(lns[0])
            continue
        jobs = [m.group(1) for ln in lns if (m := _JOB_PREFIX.search(ln))]
        if len(jobs) < 2:  # the same line for every job (a --set value): once, with the count
            res.append(f"{lns[0]} [in {len(lns)} jobs]")
            continue
        more = ", ".join(f"#{j}" for j in jobs[1:6]) + (", ..." if len(jobs) > 6 else "")
        res.append(f"{lns[0]} [the same in {len(lns) - 1} more job(s): {more}]")
    return res


def _fail_input(e: ConfigError) -> None:
    for line in _grouped(list(e.lines)):
        err.print(line, markup=False, soft_wrap=True)
    raise typer.Exit(2)


def _resolve_input(file: Path) -> Path:
    """A path, or the name of a bundled example (``paper``, ``velocity``, ...) when no such file exists;
    a ConfigError with "did you mean" for a bare name that is neither."""
    from moorsweep import examples

    p = examples.resolve(file)
    if not p.exists() and p.parent == Path(".") and (close := examples.close_names(str(p))):
        raise ConfigError([f"{p}: (file): cannot read: no such file or bundled example; did you mean "
                           f"{' or '.join(close)}? (bundled: {', '.join(examples.names())})"])
    return p


def _blame_set(e: ConfigError, overrides: dict) -> ConfigError:
    """A problem with a key given by ``--set`` names ``--set``, not the (bundled) file it was set in."""
    lines = []
    for ln in e.lines:
        for k in overrides:
            m = re.match(rf"^(?!--set)[^:]+(?:: job #\d+ \([^)]*\))?: ({re.escape(k)}: .*)$", ln)
            if m:
                ln = f"--set: {m.group(1)}"
                break
        lines.append(ln)
    return ConfigError(lines)


def _label(job) -> str:
    """``#3 (current.velocity=0.0648 cable.length=12.11)``: 4 significant digits (no 12.11111111111111)."""
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return str(v)

    c = " ".join(f"{k}={fmt(v)}" for k, v in job.coords.items())
    return f"#{job.index}" + (f" ({c})" if c else "")


def _buoyancy_note(plan) -> str | None:
    """The buoyancy warning of a plan's cases, once: the first one, and how many cases share it."""
    warns = [w for j in plan.jobs if (w := j.case.buoyancy_warning())]
    if not warns:
        return None
    distinct = list(dict.fromkeys(warns))
    more = f" (and {len(distinct) - 1} variant(s) of this note in the sweep)" if len(distinct) > 1 else ""
    return f"note: {distinct[0]}{more}"


def _interruptible(message: str):
    """A command that SIGINT (Ctrl-C) and SIGTERM (batch schedulers, `kill`) stop as an interrupt:
    pending jobs cancelled, the sweep's tables written from what finished, locks released, then
    ``message`` and exit 130 / 143.  The signals are taken at safe points only
    (:mod:`moorsweep.app.interrupts`: never inside an import, a serialisation, compiled code or a
    write), and once more when the command ends, so an interrupt always ends as one."""
    def wrap(command):
        @functools.wraps(command)  # typer reads the options from the wrapped signature
        def wrapper(*args, **kwargs):
            from moorsweep.app import interrupts

            try:
                with interrupts.deferred():
                    try:
                        return command(*args, **kwargs)
                    finally:  # also over an Exit (failed cases, bad input): the interrupt is what happened
                        interrupts.check()
            except KeyboardInterrupt as exc:  # a plain one too (raised by code, a test harness): SIGINT
                e = interrupts.as_interrupt(exc)
                err.print(message.format(signame=e.signame), markup=False, soft_wrap=True)
                raise typer.Exit(e.code) from None

        return wrapper

    return wrap


def _is_sweep(file) -> bool:
    """Whether FILE (a path or a bundled name) looks like a sweep: a top-level ``sweep:`` key.  Only a
    sweep can need workers, so a single case's run (a cached rerun above all) does not start the
    worker server (0.1 s).  A look at the text, read with the input limits (a regular file, 4 MiB),
    without parsing: a guess that only decides whether to start the server early; False when the
    file cannot be read (the run itself then says why)."""
    from moorsweep.app.limits import read_limited

    try:
        text = read_limited(_resolve_input(Path(file))).decode("utf-8", "replace")
    except (OSError, ConfigError, TypeError):
        return False
    return re.search(r"^sweep\s*:", text, re.MULTILINE) is not None


def _worker_server(command):
    """``run``: a parallel run on loky starts its worker server first, so that the workers' imports
    and kernel loading happen once, while this process reads the plan (issue 20 item 5,
    :mod:`moorsweep.app.workers`); the server is stopped whatever way the command ends."""
    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        from moorsweep.app import workers

        if kwargs.get("backend") == "loky" and kwargs.get("jobs") != 1 and not kwargs.get("dry_run") \
                and _is_sweep(kwargs.get("file")):
            workers.start_server()
        try:
            return command(*args, **kwargs)
        finally:
            workers.stop_server()

    return wrapper


@app.command()
@_interruptible("interrupted ({signame}): finished jobs are kept; rerun the same command to complete the sweep")
@_worker_server
def run(
    file: Path = typer.Argument(..., help="Case or sweep YAML file, or the name of a bundled example "
                                "(paper, velocity, length, regime, smoke, figure8, figure8_cd, paper_cfd; see `moorsweep examples`)."),
    out_dir: Path = typer.Option(DEFAULT_OUT, "--out", "-o", help="Output root directory."),
    jobs: int = typer.Option(-1, "--jobs", "-j", help="Parallel jobs; -1: as many as pay off by the estimated "
                             "cost (one, in this process, for a small sweep; up to all cores for a large one); "
                             "with --backend dask and no --scheduler, the LocalCluster's worker count (-1: all "
                             "cores)."),
    set_: list[str] = typer.Option([], "--set", metavar="KEY=VALUE", help="Override: key.path=VALUE (wins over the file)."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Print the job plan, run nothing."),
    force: bool = typer.Option(False, "--force", help="Rerun jobs that are already complete."),
    replace: bool = typer.Option(False, "--replace", help="Replace the tables in OUT/<name>/ although they are "
                                 "those of another plan (other values or --set); by default the run refuses."),
    reuse_stale: bool = typer.Option(False, "--reuse-stale", help="Keep results computed by another version of "
                                     "the solver code (by default they are computed again)."),
    backend: str = typer.Option("loky", "--backend", help="loky (local processes) or dask (dask.distributed; "
                                "needs the extra: pip install moorsweep\\[dask])."),
    scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler ADDRESS (e.g. tcp://host:8786); "
                                  "without it --backend dask starts a LocalCluster. OUT must be on a filesystem "
                                  "shared with the workers (docs/cluster.md)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Errors and results only (as moorsweep -q)."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="A line per finished job (as moorsweep -v)."),
) -> None:
    """Run a case or a sweep; writes OUT/<name>/{summary,timeseries,cables}.parquet.

    Exit codes: 0 all ok, 1 some cases failed, 2 bad input or usage, 3 the sweep is locked by another run, 130/143 interrupted (SIGINT/SIGTERM; rerun to complete).
    """
    from moorsweep.app.sweep import load_plan, parse_set

    _verbosity(quiet, verbose)
    level = _STATE["verbosity"]
    try:
        overrides = parse_set(set_)
        plan = load_plan(_resolve_input(file), overrides)
    except ConfigError as e:
        _fail_input(_blame_set(e, locals().get("overrides") or {}))
    if jobs == 0 or jobs < -1:
        err.print(f"--jobs: must be a positive number or -1 (got {jobs})")
        raise typer.Exit(2)

    from moorsweep.app.launch import check_backend, run_plan
    from moorsweep.app.workspace import COMPLETE, JOBS_DIR, REASONS, STALE, job_state
    from moorsweep.errors import BackendError, SweepLocked

    try:
        check_backend(backend, scheduler)
    except BackendError as e:
        err.print(str(e), markup=False, soft_wrap=True)
        raise typer.Exit(2)
    problem = _out_problem(out_dir, probe=not dry_run)
    if problem:
        err.print(f"--out: {out_dir}: {problem}", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    note = _buoyancy_note(plan) if level >= 0 else None  # printed once, when something runs
    from moorsweep.app.guard import plan_conflict

    conflict = None if replace else plan_conflict(plan, out_dir)
    if conflict and not dry_run:  # never replace another plan's tables silently (issue 20 item 4)
        err.print(f"{out_dir / plan.name}: holds the tables of another plan of sweep '{plan.name}' ({conflict}); "
                  f"rerun with --replace to replace them, or keep both with another --out DIR",
                  markup=False, soft_wrap=True)
        raise typer.Exit(2)

    keep = (COMPLETE, STALE) if reuse_stale else (COMPLETE,)
    def auto_jobs() -> int:  # -j -1: as many workers as pay off (issue 20 item 5), loky only
        if jobs > 0:
            return jobs
        if backend != "loky":
            return os.cpu_count() or 1
        from moorsweep.app.estimate import auto_workers

        todo = {}
        for j in plan.jobs:
            if j.case_id not in todo and (force or job_state(out_dir / JOBS_DIR / j.case_id) not in keep):
                todo[j.case_id] = j.case
        return auto_workers(list(todo.values()), out_dir / JOBS_DIR, os.cpu_count() or 1)

    if dry_run:
        from moorsweep.app.estimate import estimate, human_time

        n_workers = auto_jobs()
        states = {cid: job_state(out_dir / JOBS_DIR / cid) for cid in {j.case_id for j in plan.jobs}}
        out.print(f"sweep '{plan.name}': {len(plan.jobs)} job(s), swept: {', '.join(plan.swept) or '-'}",
                  markup=False, soft_wrap=True)
        todo = {}
        for j in plan.jobs:
            st = states[j.case_id]
            flag = "cached" if st in keep and not force else "to run"
            if flag == "to run":
                todo.setdefault(j.case_id, j.case)
            if st in REASONS:
                flag += f" ({REASONS[st]}{', --reuse-stale' if st in keep and not force else ''})"
            out.print(f"{_label(j)} [{j.case_id}] {flag}", markup=False, soft_wrap=True)
        if todo:  # (no "to run" here: that phrase marks the jobs above)
            wall, how = estimate(list(todo.values()), out_dir / JOBS_DIR, n_workers)
            out.print(f"estimated wall time: {human_time(wall)} for {len(todo)} job(s) on "
                      f"{max(1, min(n_workers, len(todo)))} worker(s) ({how})", markup=False, soft_wrap=True)
        else:
            out.print("estimated wall time: 0 s (every job is cached)", markup=False)
        if conflict:
            out.print(f"note: {out_dir / plan.name} holds the tables of another plan ({conflict}): a run needs "
                      f"--replace", markup=False, soft_wrap=True)
        raise typer.Exit(0)

    if not force:  # nothing to do (all cached, tables up to date): report without pandas or the solver
        from moorsweep.app.launch import cached_rows

        try:
            cached = cached_rows(plan, out_dir, reuse_stale=reuse_stale)
        except SweepLocked as e:
            err.print(str(e), markup=False, soft_wrap=True)
            raise typer.Exit(3)
        if cached is not None:
            _report(plan, out_dir, cached[0], set(), cached[1])
            return

    n_workers = auto_jobs()
    if n_workers == 1:
        from moorsweep.app.workers import stop_server

        stop_server()  # the jobs run in this process
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    failed, ran, why = [], set(), {}
    bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TextColumn("eta"), TimeRemainingColumn(), TextColumn("failed: {task.fields[failed]}"),
                   console=err, transient=False, disable=level < 0)
    task = None

    def on_start(n_run, n_unique, reasons):  # under the sweep's lock: what is really left to run
        nonlocal task
        why.update(reasons)
        if n_unique and note:  # the buoyancy note: once, and only when cases are computed
            err.print(note, markup=False, soft_wrap=True)
        if n_unique:  # no bar for a refused or an all-cached run
            bar.start()
        task = bar.add_task(plan.name, total=n_unique, failed=0)

    cfd_ids = list(dict.fromkeys(j.case_id for j in plan.jobs if j.case.hydro_model().reports_progress))
    cfd_tasks: dict = {}
    done_ids: set = set()

    def on_result(job, row):
        if not row.get("reused"):
            ran.add(job.case_id)
        if row["status"] != "ok":
            failed.append(job)
        done_ids.add(job.case_id)
        if level > 0:
            log = out_dir / JOBS_DIR / job.case_id / "log.txt"
            bar.console.print(f"{_label(job)} [{job.case_id}] {row['status']} {row.get('wall_s', float('nan')):.3g} s"
                              + (f": {row.get('error')} (log: {log})" if row["status"] != "ok" else ""),
                              markup=False, soft_wrap=True)
        if job.case_id in cfd_tasks:
            t = bar.tasks[cfd_tasks[job.case_id]]
            bar.update(cfd_tasks[job.case_id], completed=t.total if row["status"] == "ok" else t.completed)
        bar.update(task, advance=1, failed=len(failed))

    def poll_cfd():  # a bar with ETA per running CFD case, from the progress.json its worker writes
        from moorsweep.app.jobs import read_progress

        while not stop_poll.wait(0.5):
            for cid in cfd_ids:
                if cid in done_ids:
                    continue
                pr = read_progress(out_dir / JOBS_DIR / cid)
                if pr is None:
                    continue
                if cid not in cfd_tasks:
                    cfd_tasks[cid] = bar.add_task(f"  cfd {cid} [s]", total=pr["duration"], failed=0)
                bar.update(cfd_tasks[cid], completed=min(pr["t"], pr["duration"]))

    import threading

    stop_poll = threading.Event()
    poller = threading.Thread(target=poll_cfd, daemon=True) if cfd_ids else None
    if poller is not None:
        poller.start()
    try:
        summary = run_plan(plan, out_dir, n_jobs=n_workers, force=force, on_result=on_result, backend=backend,
                           scheduler=scheduler, on_start=on_start, reuse_stale=reuse_stale)
    except BackendError as e:
        bar.stop()
        err.print(str(e), markup=False, soft_wrap=True)
        raise typer.Exit(2)
    except SweepLocked as e:
        bar.stop()
        err.print(str(e), markup=False, soft_wrap=True)
        raise typer.Exit(3)
    except OSError as e:  # the results directory stopped being writable (full disk, permissions)
        bar.stop()
        err.print(f"--out: {out_dir}: cannot write ({e.strerror or e}{': ' + str(e.filename) if e.filename else ''})",
                  markup=False, soft_wrap=True)
        raise typer.Exit(2)
    finally:  # an interrupt goes on to _interruptible's message, after the bars are stopped here
        stop_poll.set()
        if poller is not None:
            poller.join()
        bar.stop()
        from moorsweep.app.launch import release_workers

        release_workers()  # this process exits next: its idle workers need no orderly shutdown
    _report(plan, out_dir, summary[["case_id", "status", "error"]].to_dict("records"), ran, why)


def _report(plan, out_dir: Path, rows: list[dict], ran: set, why: dict) -> None:
    """The summary line and the failures of a run (exit 1 if any case failed)."""
    from moorsweep.app.workspace import JOBS_DIR

    sweep_dir = out_dir / plan.name
    n_ok = sum(1 for r in rows if r.get("status") == "ok")
    n_run = sum(1 for j in plan.jobs if j.case_id in ran)
    run_why = [why.get(j.case_id) for j in plan.jobs if j.case_id in ran]
    kept_why = [why.get(j.case_id) for j in plan.jobs if j.case_id not in ran]
    out.print(f"{n_ok}/{len(rows)} case(s) ok, {_counted(n_run, 'run', run_why)}, "
              f"{_counted(len(rows) - n_run, 'cached', kept_why, reused=True)} -> {sweep_dir}",
              markup=False, soft_wrap=True)
    if n_ok < len(rows):
        err.print("failures:")
        labels = {j.case_id: j.label() for j in plan.jobs}
        groups: dict[str, list[str]] = {}
        for r in rows:
            if r.get("status") != "ok":
                groups.setdefault(str(r.get("error")), []).append(str(r.get("case_id")))
        for msg in sorted(groups):
            err.print(f"  {msg}", markup=False, soft_wrap=True)
            for cid in groups[msg]:
                log = out_dir / JOBS_DIR / cid / "log.txt"
                err.print(f"    {labels.get(cid, '')} [{cid}]" + (f" log: {log}" if log.is_file() else ""),
                          markup=False)
        raise typer.Exit(1)


def _counted(n: int, word: str, reasons: list, reused: bool = False) -> str:
    """``n word`` plus the reasons among those jobs: '2 run (1 made by other code, 1 corrupt)'."""
    from collections import Counter

    from moorsweep.app.workspace import REASONS

    c = Counter(r for r in reasons if r in REASONS)
    if not c:
        return f"{n} {word}"
    parts = ", ".join(f"{k} {REASONS[r]}" for r, k in sorted(c.items()))
    return f"{n} {word} ({parts}{', reused: --reuse-stale' if reused else ''})"


def _probe_write(directory: Path) -> None:
    """Create and remove a temporary file in ``directory`` (OSError when it cannot be written)."""
    import tempfile

    with tempfile.TemporaryFile(dir=directory):
        pass


def _out_problem(out_dir: Path, probe: bool = True) -> str | None:
    """Why ``--out`` cannot hold results (a file, not writable), or None.  Creates nothing."""
    p = Path(out_dir)
    if p.exists() and not p.is_dir():
        return "is a file, not a directory"
    anc = p
    while not anc.exists():
        if anc.parent == anc:
            break
        anc = anc.parent
    if not anc.is_dir():
        return f"{anc} is a file, not a directory"
    if probe:
        try:
            _probe_write(anc)
        except OSError as exc:
            return f"cannot write ({exc.strerror or exc})"
    return None


@app.command()
def plot(
    sweep_dir: Path = typer.Argument(None, help="Sweep directory (default: the newest under results/)."),
    case: list[str] = typer.Option([], "--case", help="Only these case ids in the per-case figures, written as "
                                   "<figure>_case_<ID>.png beside the all-case figures (not over them)."),
    animate: bool = typer.Option(False, "--animate", help="hydro.model cfd cases: also write an orbit + wake "
                                 "gif per case (plots/flow_<case>.gif)."),
) -> None:
    """Draw the paper-style figures of a sweep from its tables into SWEEP_DIR/plots/.

    For hydro.model cfd cases also the vorticity snapshots with the body and its cables
    (plots/flow_<case>.png) and, with --animate, an orbit + wake gif per case."""
    if sweep_dir is None:
        cands = sorted((p for p in DEFAULT_OUT.glob("*/summary.parquet")), key=lambda p: p.stat().st_mtime)
        if not cands:
            err.print(f"{DEFAULT_OUT}: no sweep found (run `moorsweep run FILE` first)")
            raise typer.Exit(2)
        sweep_dir = cands[-1].parent
    if not (sweep_dir / "summary.parquet").is_file():
        err.print(f"{sweep_dir}: summary.parquet: not found (not a sweep directory)")
        raise typer.Exit(2)
    summary = sweep_dir / "summary.parquet"
    try:
        import pyarrow.parquet as pq

        known = [str(c) for c in pq.read_table(summary, columns=["case_id"]).column("case_id").to_pylist()]
    except Exception as exc:  # noqa: BLE001 - pyarrow raises ArrowInvalid, OSError, KeyError ...
        err.print(f"{summary}: cannot read ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}); "
                  f"rerun `moorsweep run` to write it again", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    unknown = [c for c in case if c not in known]
    if unknown:
        err.print(f"--case: unknown case id(s): {', '.join(unknown)}; known: {', '.join(known[:20])}"
                  f"{' ...' if len(known) > 20 else ''}", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    from moorsweep.app.plots import make_flow_plots, make_plots

    import pyarrow as pa

    try:
        suffix = ("_case_" + "_".join(case[:3]) + (f"_and_{len(case) - 3}_more" if len(case) > 3 else "")) if case else ""
        paths = make_plots(sweep_dir, case_ids=list(case) or None, suffix=suffix)  # beside the all-case figures
        paths += make_flow_plots(sweep_dir, case_ids=list(case) or None, animate=animate)
    except (OSError, pa.ArrowException) as exc:  # a damaged table of the sweep, an unwritable plots/
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        err.print(f"{sweep_dir}: cannot read the sweep's tables or write its plots ({type(exc).__name__}: {msg}); "
                  f"rerun `moorsweep run` to write the tables again", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    for p in paths:
        out.print(str(p), markup=False, soft_wrap=True)


@app.command()
def show(
    results: Path = typer.Argument(None, help="Sweep directory, its summary.parquet, or a sweep name under "
                                   "results/ (default: the newest sweep under results/)."),
    columns: list[str] = typer.Option([], "--columns", "-c", help="Columns to show, comma-separated (after the "
                                      "swept values); 'all' for every column."),
    sort: list[str] = typer.Option([], "--sort", "-s", help="Sort by these columns, comma-separated; "
                                   "-NAME sorts descending."),
    fmt: str = typer.Option(None, "--format", "-f", help="table (default), csv, json or markdown; with "
                            "--out, guessed from its suffix (.csv, .json, .md)."),
    output: Path = typer.Option(None, "--out", "-o", help="Write to this file instead of the terminal."),
) -> None:
    """Print a sweep's summary: swept values first, chosen columns with units, failures with their reason."""
    from moorsweep.app.show import show as render_show, split_list

    try:
        text = render_show(results, split_list(columns) or None, split_list(sort) or None, fmt, output)
    except ConfigError as e:
        _fail_input(e)
    if output is None:
        sys.stdout.write(text)
        return
    from moorsweep.app.workspace import write_text

    try:
        write_text(output, text)
    except OSError as exc:
        err.print(f"--out: {output}: cannot write ({exc.strerror or exc})", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    out.print(str(output), markup=False, soft_wrap=True)


@app.command()
def validate(
    out_dir: Path = typer.Option(Path("docs"), "--out", "-o", help="Where the table and figures go."),
    quick: bool = typer.Option(False, "--quick", help="The CI subset (about 2 min: the cfd group runs its coarse D/dx 12 variant)."),
) -> None:
    """Run every validation case; print the table; write validation.{parquet,md} and figures.

    Exits 1 if a case is out of tolerance (documented model limitations excepted, see the table).
    """
    problem = _out_problem(out_dir)
    if problem:
        err.print(f"--out: {out_dir}: {problem}", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    from moorsweep.verification.validation import run_validation

    df = run_validation(out_dir, quick=quick)
    for r in df.itertuples():
        ref = "-" if r.reference != r.reference else f"{r.reference:.4g}"
        val = "-" if r.value != r.value else f"{r.value:.4g}"
        out.print(f"{r.group:<12} {r.case:<46} {r.quantity:<44} ref {ref:>10}  got {val:>10}  "
                  f"tol {r.tolerance:<22} {r.result}", markup=False, soft_wrap=True)
    failed = df[df["result"] == "FAIL"]
    out.print(_validation_counts(df) + f" -> {out_dir / 'validation.md'}", markup=False, soft_wrap=True)
    if len(failed):
        raise typer.Exit(1)


@app.command()
def export(
    fmt: str = typer.Argument(..., metavar="FORMAT", help="Target format: moordyn (MoorDyn v2 input file)."),
    file: Path = typer.Argument(..., help="Case YAML file, or a bundled example's name (paper)."),
    output: Path = typer.Option(None, "--out", "-o",
                                help="Output file (default: <case name>_moordyn.txt in the current folder)."),
    output_old: Path = typer.Option(None, "--output", hidden=True, help="The former name of --out."),
) -> None:
    """Write a case as a MoorDyn v2 input file (whole AUV as a free point, every line, current, seabed).

    The current file MoorDyn reads (current_profile*.txt) is written next to it. Mapping and what
    MoorDyn cannot represent (wake oscillators, ...): moorsweep/app/export.py. Exit 2 on bad input.
    """
    from moorsweep.app.config import load_case, read_yaml

    output = output if output is not None else output_old
    if fmt.lower() != "moordyn":
        err.print(f"FORMAT: unknown export format {fmt!r} (known: moordyn)", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    try:
        from moorsweep.app.export import export_moordyn

        path = _resolve_input(file)
        data = read_yaml(path)
        if "sweep" in data or "case" in data:
            raise ConfigError([f"{path}: (file): a sweep file; export takes one case: a case file (e.g. paper) or a "
                               f"job's case.json (results/.jobs/<id>/case.json)"])
        case = load_case(path)
        if output is None:  # the case's name names the file in this folder: one plain component (issue 22 item 19)
            from moorsweep.app.sweep import _check_name

            _check_name(case.name, str(file), names="<name>_moordyn.txt here (or give --out)")
        res = export_moordyn(case, output if output is not None else Path(f"{case.name}_moordyn.txt"),
                             source=str(file))
    except ConfigError as e:
        _fail_input(e)
    for p in res.files:
        out.print(str(p), markup=False, soft_wrap=True)


@app.command("import")
def import_(
    fmt: str = typer.Argument(..., metavar="FORMAT", help="Source format: moordyn (MoorDyn v2 input file)."),
    file: Path = typer.Argument(..., help="The MoorDyn input file (its current_profile.txt beside it)."),
    output: Path = typer.Option(None, "--out", "-o", help="Case file to write (default: <file stem>.yaml in the "
                                "current folder)."),
    force: bool = typer.Option(False, "--force", help="Overwrite the case file if it exists."),
) -> None:
    """Write a case YAML from a MoorDyn v2 input file, naming what moorsweep cannot represent.

    Mapping (the inverse of `moorsweep export moordyn`): moorsweep/app/moordyn_import.py. Exit 2 on a file
    whose mooring cannot be represented (3-D points, several free points, ...), with one line per problem.
    """
    from moorsweep.app.config import load_yaml_text, validate_case
    from moorsweep.app.moordyn_import import read_moordyn, to_yaml
    from moorsweep.app.workspace import write_text

    if fmt.lower() != "moordyn":
        err.print(f"FORMAT: unknown import format {fmt!r} (known: moordyn)", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    target = output if output is not None else Path(f"{file.stem}.yaml")
    try:
        if target.exists() and not force:
            raise ConfigError([f"--out: {target}: exists (use --force to overwrite it)"])
        imp = read_moordyn(file)
        text = to_yaml(imp, str(file))
        validate_case(load_yaml_text(text), str(target))  # what the file will say, read as `run` reads it
        write_text(target, text)
    except ConfigError as e:
        _fail_input(e)
    except OSError as exc:
        err.print(f"--out: {target}: cannot write ({exc.strerror or exc})", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    if _STATE["verbosity"] >= 0:
        for n in imp.notes:
            err.print(f"note: {n}", markup=False, soft_wrap=True)
    out.print(str(target), markup=False, soft_wrap=True)


@app.command()
def examples(
    directory: Path = typer.Argument(..., help="Where to write the example files (created if needed)."),
    force: bool = typer.Option(False, "--force", help="Overwrite files that exist."),
) -> None:
    """Write the bundled example case and sweep files into DIRECTORY (then: moorsweep run DIRECTORY/paper.yaml)."""
    from moorsweep import examples as ex

    if directory.exists() and not directory.is_dir():
        err.print(f"{directory}: is a file, not a directory", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    srcs = [ex.path(n) for n in ex.names()]
    clash = [directory / p.name for p in srcs if (directory / p.name).exists()]
    if clash and not force:
        err.print(f"{directory}: would overwrite {', '.join(p.name for p in clash)} (use --force)", markup=False,
                  soft_wrap=True)
        raise typer.Exit(2)
    try:
        directory.mkdir(parents=True, exist_ok=True)
        from moorsweep.app.workspace import write_text

        for p in srcs:
            write_text(directory / p.name, p.read_text())
    except OSError as exc:
        err.print(f"{directory}: cannot write ({exc.strerror or exc})", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    for p in srcs:
        out.print(str(directory / p.name), markup=False, soft_wrap=True)


@app.command()
def schema(
    kind: str = typer.Argument("any", help="case, sweep, or any (a file of either kind)."),
) -> None:
    """Print the JSON Schema of case and sweep files (units and sources in the descriptions).

    Save it and point your editor at it for completion and checking, e.g. with the first line
    `# yaml-language-server: $schema=moorsweep.schema.json` in a YAML file (VS Code YAML extension).
    """
    import json

    from moorsweep.app.schema import json_schema

    try:
        doc = json_schema(kind)
    except ValueError as exc:
        err.print(f"schema: {exc}", markup=False, soft_wrap=True)
        raise typer.Exit(2)
    typer.echo(json.dumps(doc, indent=1))


_NO_TOLERANCE_WHY = {"convergence": "steps coarser than the default are reported, not judged",
                     "paper": "a comparison with the paper, not a validation",
                     "paper (CFD)": "a comparison with the paper, not a validation",
                     "fast vs CFD": "the CFD run has no dominant Y period in its window"}
_LITERATURE_WHY = "the literature set against the experiments, a comparison (its implementation: wake impl)"
_NO_TOLERANCE_WHY.update({g: _LITERATURE_WHY for g in ("wake V1", "wake V2", "wake V3")})


def _validation_counts(df) -> str:
    """'34 rows: 26 pass, 0 fail, 4 known limitations, 4 without a tolerance (why), 1 skipped (why)'."""
    n = {k: int((df["result"] == k).sum()) for k in ("pass", "FAIL", "known limitation")}
    parts = [f"{n['pass']} pass", f"{n['FAIL']} fail",
             f"{n['known limitation']} known limitation{'s' if n['known limitation'] != 1 else ''}"]
    unjudged = df[~df["result"].isin(list(n))]
    # a label row (e.g. "trajectory class: periodic") carries its result in the text, not in value
    label = unjudged["quantity"].astype(str).str.startswith("trajectory class")
    skipped = unjudged[unjudged["value"].isna() & ~label]  # nothing measured: the group did not run
    no_tol = unjudged[unjudged["value"].notna() | label]
    if len(no_tol):
        by_why: dict[str, list[str]] = {}  # groups that share a reason are named together
        for g in dict.fromkeys(no_tol["group"]):
            by_why.setdefault(_NO_TOLERANCE_WHY.get(g, "no tolerance defined"), []).append(g)
        why = "; ".join(f"{', '.join(gs)}: {w}" for w, gs in by_why.items())
        parts.append(f"{len(no_tol)} without a tolerance ({why})")
    if len(skipped):
        why = "; ".join(f"{g}: {c}" for g, c in dict.fromkeys(zip(skipped["group"], skipped["case"])))
        parts.append(f"{len(skipped)} skipped ({why})")
    return f"{len(df)} rows: " + ", ".join(parts)


@app.command()
@_interruptible("interrupted ({signame}): the CFD jobs keep their checkpoints; rerun the same command to continue")
def verify(
    results: Path = typer.Argument(..., help="A finished fast-model sweep's folder, OUT/<name>."),
    cases: int = typer.Option(3, "--cases", "-k", help="How many cases to check with the flow solver (chosen "
                              "automatically: the largest amplitude, cases near a 2:1 or 1:1 resonance, the ends "
                              "of each swept range)."),
    case: list[str] = typer.Option([], "--case", help="Check this case id instead (repeatable; a unique prefix "
                                   "is enough)."),
    set_: list[str] = typer.Option([], "--set", help="Override for the CFD runs, e.g. cfd.cells_per_d=32."),
    jobs: int = typer.Option(1, "--jobs", "-j", help="Parallel CFD jobs (each uses one core)."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Print the cases, their CFD job ids and the estimated "
                                 "wall time; run nothing."),
    force: bool = typer.Option(False, "--force", help="Rerun CFD jobs that are already complete."),
) -> None:
    """Check a fast sweep with the flow solver: run K of its cases coupled to the 2-D CFD and write
    RESULTS/verify/fast_vs_cfd.{csv,md,png} and cfd_* columns in its summary.

    The CFD jobs are ordinary jobs of the same results root (resumable, cached). Exit codes: 0 done
    (the table says which cases meet the gate), 1 a CFD run failed, 2 bad input, 130/143 interrupted.
    """
    from moorsweep.app.sweep import parse_set
    from moorsweep.app.verify import estimate_s, load_fast, select, verify_plan
    from moorsweep.app.workspace import COMPLETE, JOBS_DIR, job_state

    if jobs < 1:
        err.print(f"--jobs: must be a positive number (got {jobs})")
        raise typer.Exit(2)
    try:
        fs = load_fast(results)
        chosen = select(fs, cases, case)
        plan, mapping = verify_plan(fs, chosen, parse_set(set_))
    except ConfigError as e:
        _fail_input(e)
    states = {j.case_id: job_state(fs.out_root / JOBS_DIR / j.case_id) for j in plan.jobs}
    todo = {cid for cid, st in states.items() if force or st != COMPLETE}
    est, basis = estimate_s(plan, fs.out_root, jobs, todo)
    out.print(f"verify '{fs.name}': {len(plan.jobs)} case(s) with the flow solver "
              f"(D/dx {plan.jobs[0].case.cfd.cells_per_d if plan.jobs else '-'}), sweep '{plan.name}'", markup=False, soft_wrap=True)
    for j in plan.jobs:
        fid, why = mapping[j.case_id]
        out.print(f"  fast {fid} ({why}) -> cfd {j.case_id} {'to run' if j.case_id in todo else 'cached'}",
                  markup=False, soft_wrap=True)
    h, m = divmod(int(round(est / 60.0)), 60)
    out.print(f"estimated wall time: {f'{h} h ' if h else ''}{m} min for {len(todo)} CFD run(s) on {jobs} "
              f"process(es) [{basis}]", markup=False, soft_wrap=True)
    if dry_run:
        raise typer.Exit(0)

    from moorsweep.app.launch import run_plan
    from moorsweep.app.verify import comparison, write_outputs
    from moorsweep.errors import SweepLocked

    def on_result(job, row):
        fid, _ = mapping[job.case_id]
        out.print(f"  cfd {job.case_id} (fast {fid}): {row['status']}"
                  + (f" ({row.get('error')})" if row["status"] != "ok" else ""), markup=False, soft_wrap=True)

    try:
        summary = run_plan(plan, fs.out_root, n_jobs=jobs, force=force, on_result=on_result)
    except SweepLocked as e:
        err.print(str(e), markup=False, soft_wrap=True)
        raise typer.Exit(3)
    table = comparison(fs, summary, mapping)
    vdir = write_outputs(fs, table, fs.out_root / plan.name)
    n_ok = int(table["passed"].fillna(False).sum()) if "passed" in table else 0
    n_run = int((table["cfd_status"] == "ok").sum())
    out.print(f"{n_ok} of {n_run} verified case(s) within the gate; {vdir}/fast_vs_cfd.md, fast_vs_cfd.png; "
              f"summary columns cfd_verified, cfd_amp_y_rms_m, cfd_period_y_s", markup=False, soft_wrap=True)
    if n_run < len(table):
        raise typer.Exit(1)


def main() -> None:  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
