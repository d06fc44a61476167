"""Issue 22 (hardening): the validation rows that overstated, damaged files, hostile inputs, stale
results.  Each test names the item of issue 22 it guards and fails on the code before the fix."""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from moorsweep.app.cli import app

ROOT = Path(__file__).parent.parent
runner = CliRunner()


# ---- item 26: the pyarrow floor ------------------------------------------------------------------


def _version_tuple(text: str) -> tuple[int, ...]:
    return tuple(int(x) for x in re.findall(r"\d+", text)[:3]) + (0,) * (3 - len(re.findall(r"\d+", text)[:3]))


def test_pyarrow_floor_excludes_cve_2023_47248():
    """Item 26: pyarrow 0.14.0 ... 14.0.0 deserialise arbitrary Python objects from crafted Parquet or
    IPC files (CVE-2023-47248, fixed in 14.0.1): the declared floor must exclude them."""
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    (spec,) = [d for d in deps if re.match(r"pyarrow\b", d)]
    floor = re.search(r">=\s*([\d.]+)", spec)
    assert floor, spec
    assert _version_tuple(floor.group(1)) >= (14, 0, 1), spec


# ---- items 27-30: validation rows and texts ------------------------------------------------------


def test_moorpy_current_reference_has_line_drag():
    """Item 27: the MoorPy reference of the two-line paper mooring in current must put current drag
    on the lines (``currentMod = 1``).  Without it MoorPy's x_eq is 0.02535 m (no line drag) and
    moorsweep's 0.02468 m is 2.64 % off; with it 0.02454 m, moorsweep +0.57 %.  Bound 1 %: the
    remaining difference is MoorPy's uniform-load approximation of the line drag (moorpy/line.py
    fCurrent spread as a uniform load), measured 0.57 %."""
    pytest.importorskip("moorpy")
    from moorsweep.verification.validation import moorpy_current_rows

    rows = {r.quantity: r for r in moorpy_current_rows()}
    x = rows["current offset x_eq [m]"]
    assert abs(x.value / x.reference - 1) < 0.01, (x.value, x.reference)
    assert x.passed and x.tolerance == "±2 %"
    assert "drag on the lines" in x.source


def test_displaced_buoyancy_text_matches_the_computed_value():
    """Item 28: the schema text of auv.buoyancy quotes rho g V - m g of the default slice; it said
    241 N, the value is 236.7 N.  Bound: the text's one decimal (0.05 N)."""
    from moorsweep.app.config import Auv, Case

    desc = Auv.model_fields["buoyancy"].description
    m = re.search(r"([\d.]+) N for Hu's data", desc)
    assert m, desc
    assert abs(float(m.group(1)) - Case().displaced_net_buoyancy()) <= 0.05


def test_buoyancy_note_is_neutral_and_printed_once_per_run(tmp_path):
    """Item 29: the note on the given net buoyancy states what 49 N means (a hull displacing 91.7 %
    of the 1-m cylinder), does not say the inputs disagree, and is one line per run even when the
    jobs' values differ (two AUV masses here)."""
    from moorsweep.app.config import Case

    assert f"{100 * Case().displaced_fraction():.1f}" == "91.7"  # (205.4 kg g + 49 N) / (rho g pi D^2/4 x 1 m)
    sweep = tmp_path / "s.yaml"
    sweep.write_text("name: s\ncase: {}\nset: {solver.duration: 20.0}\n"
                     "sweep: {params: {auv.mass: [1438.0, 1400.0], cable.length: [12.0, 13.0]}}\n")
    res = runner.invoke(app, ["run", str(sweep), "--out", str(tmp_path / "out"), "-j", "1"])  # the note comes
    assert res.exit_code == 0, res.output  # only when cases are computed (issue 20 item 6)
    notes = [ln for ln in res.output.splitlines() if "net_buoyancy" in ln]
    assert len(notes) == 1, notes
    assert notes[0].startswith("note: ") and "91.7 %" in notes[0]
    assert not re.search(r"disagree|inconsistent|wrong", notes[0])
    assert "auv.buoyancy: displaced" in notes[0]  # both choices named


_CASE_WORDS = {"the paper case": "v0.0809 L12 a10", "L = 14 m": "v0.0648 L14 a10",
               "the a = 5 m candidate": "v0.0809 L12 a5"}


def test_readme_names_the_finest_cfd_grid_of_each_case():
    """Item 30: every statement "D/dx NN for <case>[, <case>] [and <case>]" about the fast-vs-CFD
    comparison, in the README and in docs/results.md (where the README's findings moved, issue 23
    item 6), names the finest stored CFD grid of that case (paper_cfd.csv); the README said
    D/dx 32 for the a = 5 m candidate in one place and D/dx 48 in another."""
    table = pd.read_csv(ROOT / "moorsweep" / "verification" / "data" / "paper_cfd.csv")
    cfd = table[table["model"].str.fullmatch(r"cfd(-dx\d+)?")].copy()
    cfd["cells"] = [16 if m == "cfd" else int(m[6:]) for m in cfd["model"]]
    finest = cfd.sort_values("cells").groupby("case")["cells"].last()
    text = " ".join(((ROOT / "README.md").read_text() + (ROOT / "docs" / "results.md").read_text()).split())
    names = "|".join(re.escape(k) for k in _CASE_WORDS)
    found = 0
    for m in re.finditer(rf"D/dx (\d+) for ((?:{names})(?:(?:,| and|, and) (?:{names}))*)", text):
        for name in re.findall(names, m.group(2)):
            found += 1
            assert int(m.group(1)) == finest[_CASE_WORDS[name]], (m.group(0), finest[_CASE_WORDS[name]])
    assert found >= 3  # the statements exist (docs/results.md "Validation groups" and "Against Hu et al.")


# ---- item 13: the code identity covers the app code that decides a job's numbers ----------------

CONFIGS = ROOT / "configs"
SHORT = ["--set", "solver.duration=20", "--set", "analysis.window=[10, 20]", "-j", "1"]


def _run(out: Path, *extra: str, case: Path = CONFIGS / "paper.yaml"):
    return runner.invoke(app, ["run", str(case), "--out", str(out), *SHORT, *extra])


def _job_dirs(out: Path) -> list[Path]:
    return sorted((out / ".jobs").iterdir())


def test_app_hash_covers_every_module_a_job_runs():
    """Item 13: every moorsweep module a job process imports, outside core/ and cfd/ (the solver
    hash), is in the app hash or in identity.NOT_NUMBERS with its reason; a byte changed in any
    hashed file changes the hash."""
    import shutil
    import subprocess
    import sys
    import tempfile

    from moorsweep.app import identity

    code = ("import sys, tempfile\n"
            "from moorsweep.app.config import Case\n"
            "from moorsweep.app.jobs import run_job\n"
            "c = Case.model_validate({'solver': {'duration': 10.0}})\n"
            "row = run_job(c.model_dump(mode='json'), 'x', tempfile.mkdtemp(), {})\n"
            "assert row['status'] == 'ok', row\n"
            "print(sorted(m for m in sys.modules if m == 'moorsweep' or m.startswith('moorsweep.')))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    mods = eval(out.stdout.strip().splitlines()[-1])
    files = set()
    for m in mods:
        rel = m.removeprefix("moorsweep").lstrip(".").replace(".", "/")
        if rel.split("/")[0] in ("core", "cfd"):
            continue
        if (identity.PACKAGE / rel).is_dir():  # a package: its __init__.py (none: a namespace, no code)
            rel = f"{rel}/__init__.py".lstrip("/")
            if (identity.PACKAGE / rel).is_file():
                files.add(rel)
        else:
            files.add(rel + ".py")
    assert "app/config.py" in files and "app/jobs.py" in files
    assert files <= set(identity.APP_MODULES) | set(identity.NOT_NUMBERS), files
    with tempfile.TemporaryDirectory() as tmp:
        for name in identity.APP_MODULES:
            (Path(tmp) / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(identity.PACKAGE / name, Path(tmp) / name)
        assert identity.app_hash(Path(tmp)) == identity.app_hash()
        for name in identity.APP_MODULES:
            f = Path(tmp) / name
            f.write_bytes(f.read_bytes() + b"\n# edited\n")
            identity._CACHE.pop(Path(tmp), None)
            assert identity.app_hash(Path(tmp)) != identity.app_hash(), name


def test_every_coefficient_set_file_is_in_the_app_hash():
    """Item 13 with the coefficient sets as package data (issue 23 item 6): config.py turns the files
    under app/data/ into parameters, so each is hashed like code."""
    from moorsweep.app import identity

    data = {f"app/data/{p.name}" for p in (identity.PACKAGE / "app" / "data").iterdir() if p.is_file()}
    assert "app/data/coefficient_sets.json" in data
    assert data <= set(identity.APP_MODULES), data - set(identity.APP_MODULES)


def test_job_made_by_other_app_code_is_recomputed(tmp_path, monkeypatch):
    """Item 13: a job made by another app/config.py or app/jobs.py (another app hash) is stale:
    the rerun computes it again ("1 run (1 made by other code)"), not "0 run, 1 cached"."""
    from moorsweep.app import identity
    from moorsweep.app.workspace import STALE, job_state

    out = tmp_path / "out"
    assert _run(out).exit_code == 0
    (jd,) = _job_dirs(out)
    st = json.loads((jd / "status.json").read_text())
    assert st["app_hash"] == identity.app_hash()
    monkeypatch.setattr(identity, "app_hash", lambda package=None: "f" * 16)  # as if config.py was edited
    assert job_state(jd) == STALE
    res = _run(out)
    assert res.exit_code == 0, res.output
    assert "1 run (1 made by other code), 0 cached" in res.output, res.output
    assert json.loads((jd / "status.json").read_text())["app_hash"] == "f" * 16


# ---- items 5-9, 21: hostile input is a one-line error, exit 2, quickly, nothing written ----------

BAD = ROOT / "tests" / "bad_inputs"


def _refused(args: list[str], out: Path, within_s: float = 20.0) -> str:
    """Run `moorsweep run ARGS --out OUT`; assert exit 2, one line naming a file, nothing under OUT,
    within ``within_s`` (the alias bomb took 47 s and 836 MB before the fix)."""
    import time

    t0 = time.perf_counter()
    res = runner.invoke(app, ["run", *args, "--out", str(out)])
    wall = time.perf_counter() - t0
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2, res.output
    assert len(lines) == 1 and "Traceback" not in res.output, res.output
    assert not out.exists()
    assert wall < within_s, wall
    return lines[0]


@pytest.mark.parametrize("name,expect", [
    ("alias_bomb", "more than 500,000 values once its aliases are expanded"),
    ("deep_nesting", "nested deeper than 32 levels"),
    ("recursive_alias", "recursive document"),
    ("duplicate_key", "duplicate key 'current' (first at line 2)"),
    ("grid_overflow", "grid of 18446744073709551616 jobs exceeds the limit of 100000"),
])
def test_hostile_yaml_is_refused_quickly(name, expect, tmp_path):
    """Items 5, 6, 7, 21: an alias bomb (hang, 836 MB), 5000 levels of '[' (RecursionError), four
    linspaces of 65536 (the job count wrapped to 0 in int64) and a duplicate key (kept silently)."""
    line = _refused([str(BAD / f"{name}.yaml")], tmp_path / "out")
    assert expect in line, line


def test_zip_sweep_over_the_job_limit_is_refused(tmp_path):
    """Item 8: the job limit holds in zip mode too (10^6 explicit values planned for 40 min).  The
    list is an alias of a 100 001-value list, so the file stays small."""
    from moorsweep.app.sweep import MAX_JOBS

    vals = ", ".join(f"{12 + i * 1e-6:.6f}" for i in range(MAX_JOBS + 1))
    f = tmp_path / "zip.yaml"
    f.write_text(f"case: {{}}\nsweep:\n  mode: zip\n  params:\n    cable.length: &v [{vals}]\n"
                 f"    cable.cdn: *v\n")
    line = _refused([str(f)], tmp_path / "out", within_s=60)
    assert f"zip of {MAX_JOBS + 1} jobs exceeds the limit of {MAX_JOBS}" in line, line


@pytest.mark.parametrize("how", ["argument", "case key", "fifo"])
def test_a_device_or_fifo_is_not_read(how, tmp_path):
    """Item 9: `moorsweep run /dev/zero` and `case: /dev/zero` read forever (MemoryError); a FIFO
    would block.  Only regular files are read."""
    import os

    if how == "argument":
        args = ["/dev/zero"]
    elif how == "case key":
        os.symlink("/dev/zero", tmp_path / "zero.yaml")
        f = tmp_path / "s.yaml"
        f.write_text("case: zero.yaml\nsweep: {params: {cable.length: [12.0]}}\n")
        args = [str(f)]
    else:
        fifo = tmp_path / "fifo.yaml"
        os.mkfifo(fifo)
        args = [str(fifo)]
    line = _refused(args, tmp_path / "out", within_s=10)
    assert "not a regular file" in line, line


def test_a_file_over_the_size_limit_is_refused(tmp_path):
    """Item 9 (and the README's limits): a case or sweep file over 4 MiB is refused unread."""
    from moorsweep.app.limits import MAX_FILE_BYTES

    f = tmp_path / "big.yaml"
    f.write_bytes(b"# " + b"x" * MAX_FILE_BYTES + b"\n")
    line = _refused([str(f)], tmp_path / "out")
    assert "larger than the limit of 4 MiB" in line, line


def test_merge_keys_still_work_beside_the_duplicate_key_check(tmp_path):
    """Item 21: a YAML merge (`<<: *line`, then a key of its own that overrides a merged one) is
    not a duplicate key."""
    from moorsweep.app.sweep import load_plan

    f = tmp_path / "m.yaml"
    f.write_text("mooring:\n  lines:\n    - &line {anchor: [-10.0, -6.0], length: 12.0, diameter: 0.02}\n"
                 "    - {<<: *line, anchor: [10.0, -6.0]}\n")
    (job,) = load_plan(f).jobs
    assert [tuple(ln.anchor) for ln in job.case.mooring.lines] == [(-10.0, -6.0), (10.0, -6.0)]
    assert job.case.mooring.lines[1].length == 12.0


@pytest.mark.parametrize("text,expect", [
    ("auv: {release: [.nan, 0.0]}\n", "auv.release: must be finite"),
    ("auv: {release: [0.0, .inf]}\n", "auv.release: must be finite"),
    ('name: "two\\nlines"\n', "name: must be a plain directory name"),
    ('name: m\ncase: {name: "a\\tb"}\n', "name: must be 1-200 characters of one line"),
])
def test_nan_release_and_control_characters_are_input_errors(text, expect, tmp_path):
    """Item 21: a NaN release passed validation and failed in the job ("slack line folds onto
    itself") after writing it; a name with a newline was accepted."""
    f = tmp_path / "c.yaml"
    f.write_text(text)
    line = _refused([str(f)], tmp_path / "out")
    assert expect in line, line


def test_error_line_of_a_huge_value_is_short_and_fast():
    """Item 5: the error formatter repr()'d the whole (alias-expanded) value before shortening it."""
    import time

    from moorsweep.app.config import _short

    big = [[0.5] * 1000] * 1000  # 10^6 values, shared rows as an alias expansion makes them
    t0 = time.perf_counter()
    s = _short(big)
    assert time.perf_counter() - t0 < 0.05  # a full repr takes ~0.3 s on the 2-core machine
    assert len(s) <= 60 and s.startswith("[[0.5, 0.5")


# ---- items 11, 12: files of the results folder that are not what they claim --------------------


def test_metadata_json_not_an_object_is_rewritten(tmp_path):
    """Item 11: a metadata.json of valid JSON that is not an object made every rerun fail with an
    AttributeError; it is a table out of date, written again."""
    out = tmp_path / "out"
    assert _run(out).exit_code == 0
    for junk in ("[1, 2]", "null", '"x"'):
        (out / "paper" / "metadata.json").write_text(junk)
        res = _run(out)
        assert res.exit_code == 0 and "0 run, 1 cached" in res.output, res.output
        assert isinstance(json.loads((out / "paper" / "metadata.json").read_text()), dict)


def test_manifest_naming_a_device_is_corrupt_not_read(tmp_path):
    """Item 12: a status.json manifest entry naming /dev/zero hung --dry-run (job_state read it to
    checksum it); a name that is not a product makes the job corrupt, unread."""
    from moorsweep.app.workspace import CORRUPT, job_state

    out = tmp_path / "out"
    assert _run(out).exit_code == 0
    (jd,) = _job_dirs(out)
    st = json.loads((jd / "status.json").read_text())
    st["products"]["/dev/zero"] = {"size": 0, "sha256": "0" * 64}
    (jd / "status.json").write_text(json.dumps(st))
    assert job_state(jd) == CORRUPT
    res = runner.invoke(app, ["run", str(CONFIGS / "paper.yaml"), "--out", str(out), *SHORT, "--dry-run"])
    assert res.exit_code == 0 and "to run (corrupt)" in res.output, res.output


# ---- item 14: duplicate swept values -------------------------------------------------------------


def test_duplicate_swept_values_are_refused(tmp_path):
    """Item 14: `cable.length: [12, 12.0, 13.0]` stored one case's time series twice under one id
    and said "3 run" when 2 ran; a repeated value is now a one-line error."""
    line = _refused([str(BAD / "duplicate_swept_values.yaml")], tmp_path / "out")
    assert "job #1 (cable.length=12.0) is the same case as job #0 (cable.length=12)" in line, line


# ---- item 19: the export's default file name -----------------------------------------------------


def test_export_name_cannot_leave_the_folder(tmp_path, monkeypatch):
    """Item 19: `moorsweep export moordyn` with `name: ../../EVIL` wrote outside the working folder."""
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    f = work / "evil.yaml"
    f.write_text("name: ../../EVIL\n")
    res = runner.invoke(app, ["export", "moordyn", str(f)])
    assert res.exit_code == 2, res.output
    assert "name: must be a plain" in res.output and "(got '../../EVIL')" in res.output
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a", "b", "evil.yaml"]
    res = runner.invoke(app, ["export", "moordyn", str(f), "--output", str(work / "ok.txt")])
    assert res.exit_code == 0, res.output  # an explicit --output is the user's choice


# ---- items 1, 16, 17, 23: CFD checkpoints --------------------------------------------------------

# the coarse CFD paper case of tests/test_cfd_app.py (~1 s of wall per simulated second here),
# 6 s long, a checkpoint every simulated second
CFD_SET = {"hydro": {"model": "cfd"}, "solver": {"duration": 6.0, "output_dt": 0.1},
           "analysis": {"window": None},
           "cfd": {"cells_per_d": 6, "length_d": 14.0, "width_d": 8.0, "body_x_d": 4.0, "snapshot_dt": 1.0,
                   "checkpoint_dt": 1.0}}


def _cfd_case(**cfd) -> dict:
    from moorsweep.app.config import load_case

    d = load_case(CONFIGS / "paper.yaml").model_dump(mode="json")
    for sec, vals in CFD_SET.items():
        d[sec] = {**d[sec], **vals} if isinstance(vals, dict) and isinstance(d.get(sec), dict) else vals
    d["cfd"].update(cfd)
    return d


def _interrupted(job_dir: Path, case: dict, stop_at: float = 3.5) -> None:
    """Run the job until the flow reaches ``stop_at`` s, then interrupt it as Ctrl-C would: the
    checkpoints of 3 s (last) and 2 s (previous) are left, no status."""
    from moorsweep.app import jobs

    real = jobs._CfdRun.accept

    def accept(self, t_end, *a):
        if t_end >= stop_at:
            raise KeyboardInterrupt
        return real(self, t_end, *a)

    mp = pytest.MonkeyPatch()
    mp.setattr(jobs._CfdRun, "accept", accept)
    try:
        with pytest.raises(KeyboardInterrupt):
            jobs.run_job(case, job_dir.name, str(job_dir), {})
    finally:
        mp.undo()
    assert not (job_dir / "status.json").exists()


@pytest.fixture(scope="module")
def cfd_runs(tmp_path_factory):
    """A clean run of the coarse CFD case and a copy of it interrupted at 3.5 s."""
    from moorsweep.app.jobs import run_job
    from moorsweep.cfd import FlowSolver

    base = tmp_path_factory.mktemp("cfd")
    case = _cfd_case()
    clean = base / "clean" / "job"
    row = run_job(case, "job", str(clean), {})
    assert row["status"] == "ok", row
    stopped = base / "stopped" / "job"
    _interrupted(stopped, case)
    assert FlowSolver.load(stopped / "flow_checkpoint.npz").t == pytest.approx(3.0)
    assert FlowSolver.load(stopped / "flow_checkpoint.prev.npz").t == pytest.approx(2.0)
    return case, clean, stopped


def _same_results(a: Path, b: Path) -> None:
    from moorsweep.cfd.snapshots import read_snapshots

    for name in ("timeseries.parquet", "cables.parquet"):
        pd.testing.assert_frame_equal(pd.read_parquet(a / name), pd.read_parquet(b / name), check_exact=True)
    fa, fb = read_snapshots(a / "flow.npz"), read_snapshots(b / "flow.npz")
    for k in ("t", "body_pos", "vorticity", "u", "v"):
        assert (fa[k] == fb[k]).all(), k


@pytest.mark.parametrize("damage", ["truncated", "empty", "flipped byte"])
def test_damaged_checkpoint_is_set_aside_and_the_previous_one_resumed(damage, cfd_runs, tmp_path):
    """Item 1: a truncated, empty or byte-flipped flow_checkpoint.npz failed the job (BadZipFile,
    EOFError) and was deleted, so only a second rerun worked, from t = 0.  Now the damage is found
    (zip CRC-32), the file set aside and the previous checkpoint (2 s) resumed, in one run, with
    the clean run's results bit for bit."""
    import shutil

    from moorsweep.app.jobs import run_job

    case, clean, stopped = cfd_runs
    jd = tmp_path / "job"
    shutil.copytree(stopped, jd)
    f = jd / "flow_checkpoint.npz"
    data = bytearray(f.read_bytes())
    if damage == "truncated":
        data = data[: len(data) // 2]
    elif damage == "empty":
        data = bytearray()
    else:
        data[len(data) // 3] ^= 0x10  # inside the flow arrays: numpy.load alone does not notice
    f.write_bytes(bytes(data))
    row = run_job(case, "job", str(jd), {})
    assert row["status"] == "ok", row
    assert row["cfd_resumed_at_s"] == pytest.approx(2.0)
    assert (jd / "flow_checkpoint.npz.damaged").is_file()
    assert not (jd / "flow_checkpoint.npz").exists() and not (jd / "flow_checkpoint.prev.npz").exists()
    _same_results(jd, clean)


def test_checkpoint_of_another_job_is_not_resumed(cfd_runs, tmp_path):
    """Item 17: a checkpoint copied from another case's job was resumed silently; it carries its job
    id and another job starts from 0."""
    import shutil

    from moorsweep.app.jobs import run_job

    case, clean, stopped = cfd_runs
    jd = tmp_path / "other"
    jd.mkdir()
    for n in ("flow_checkpoint.npz", "flow_checkpoint.prev.npz"):
        shutil.copyfile(stopped / n, jd / n)
    row = run_job(case, "other", str(jd), {})  # the same case, under another job id
    assert row["status"] == "ok" and row["cfd_resumed_at_s"] != row["cfd_resumed_at_s"], row  # NaN: from 0


def test_checkpoint_dt_is_not_part_of_the_job_id_nor_of_the_resume_check(cfd_runs, tmp_path):
    """Item 23: cfd.checkpoint_dt made another job id (a long case restarted when it changed).  Every
    value now has the default's id, so the ids of every other CFD job are those of before; a
    checkpoint written at one cfd.checkpoint_dt is resumed at another."""
    import hashlib
    import shutil

    from moorsweep.app.config import Case
    from moorsweep.app.jobs import run_job
    from moorsweep.app.sweep import canonical_json, job_digest

    ids = {job_digest(Case.model_validate(_cfd_case(checkpoint_dt=v))) for v in (1.0, 2.0, 50.0)}
    assert len(ids) == 1
    c = Case.model_validate(_cfd_case(checkpoint_dt=50.0))  # the default: the id as computed before the fix
    data = c.model_dump(mode="json", exclude={"name"})
    data["cfd"].pop("backend")
    data["cfd"].pop("marker_retraction")
    assert job_digest(c) == hashlib.sha256(canonical_json(data).encode()).hexdigest()
    case, clean, stopped = cfd_runs
    jd = tmp_path / "job"
    shutil.copytree(stopped, jd)
    row = run_job(_cfd_case(checkpoint_dt=2.0), "job", str(jd), {})
    assert row["status"] == "ok" and row["cfd_resumed_at_s"] == pytest.approx(3.0), row
    _same_results(jd, clean)


def test_full_disk_at_the_end_of_a_cfd_job_keeps_its_checkpoint(cfd_runs, tmp_path, monkeypatch):
    """Item 16: a full disk while writing flow.npz failed the job and deleted its checkpoint (the
    rerun started from 0).  Now the write error stops the run and the checkpoint stays."""
    import errno
    import shutil

    from moorsweep.app import jobs

    case, clean, stopped = cfd_runs
    jd = tmp_path / "job"
    shutil.copytree(stopped, jd)

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(jd / "flow.npz"))

    monkeypatch.setattr(jobs, "_write_flow", full)
    with pytest.raises(OSError):
        jobs.run_job(case, "job", str(jd), {})
    assert (jd / "flow_checkpoint.npz").is_file() and not (jd / "status.json").exists()
    monkeypatch.undo()
    row = jobs.run_job(case, "job", str(jd), {})
    assert row["status"] == "ok" and row["cfd_resumed_at_s"] >= 3.0 - 1e-9, row


def test_full_disk_in_a_fast_sweep_is_one_line_exit_2(tmp_path, monkeypatch):
    """Item 16: on a full disk every job of a fast sweep became a failed row (exit 1); the run now
    stops with `--out: ... cannot write`, exit 2."""
    import errno

    from moorsweep.app import jobs

    def full(path, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(jobs, "write_parquet", full)
    res = _run(tmp_path / "out")
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip() and not ln.startswith(("note:", "paper "))]
    assert len(lines) == 1 and "cannot write (No space left on device" in lines[0], res.output


# ---- items 3, 4: the flow domain's bounds --------------------------------------------------------


@pytest.mark.parametrize("setting,expect", [
    ("cfd.length_d=1e308", "cfd.length_d: Input should be less than or equal to 1000"),
    ("cfd.body_x_d=38.7", "cfd.body_x_d: must keep the body inside the domain"),
    ("cfd.body_x_d=0.1", "cfd.body_x_d: must keep the body inside the domain"),
    ("cfd.width_d=0.5", "cfd.width_d: must be at least 3 D"),
    ("cfd.cells_per_d=4", "cfd.cells_per_d: Input should be greater than or equal to 6"),
])
def test_flow_domain_out_of_bounds_is_one_line_exit_2(setting, expect, tmp_path):
    """Items 3, 4: cfd.length_d=1e308 raised OverflowError (even with --dry-run); a body at the inlet or
    outlet, a domain narrower than the body or D/dx 4 were accepted, then IndexError / LinAlgError."""
    line = _refused([str(CONFIGS / "paper.yaml"), "--set", "hydro.model=cfd", "--set", setting, "--dry-run"],
                    tmp_path / "out")
    assert expect in line, line


def test_smallest_flow_domain_allowed_runs(tmp_path):
    """Items 3, 4: the bounds' edge (1 D of water before, after and beside the body at D/dx 6) runs:
    the bounds refuse only what fails."""
    from moorsweep.app.jobs import run_job

    row = run_job(_cfd_case(length_d=3.0, width_d=3.0, body_x_d=1.5), "edge", str(tmp_path / "edge"), {})
    assert row["status"] == "ok", row


# ---- items 2, 10: damaged products are reported, never read into a traceback -------------------


def _two_jobs(tmp_path: Path) -> Path:
    f = tmp_path / "two.yaml"
    f.write_text(f"name: two\ncase: {CONFIGS / 'paper.yaml'}\nsweep: {{params: {{cable.length: [12.0, 13.0]}}}}\n")
    return f


def test_interrupt_beside_a_damaged_cached_product_exits_130(tmp_path, monkeypatch):
    """Item 10: the tables were rebuilt at the end from unchecked files, so a truncated product of a
    job not yet rerun raised ArrowInvalid over the interrupt (a traceback, not exit 130)."""
    from moorsweep.app import launch

    sw, out = _two_jobs(tmp_path), tmp_path / "out"
    assert _run(out, case=sw).exit_code == 0
    jd = _job_dirs(out)[1]
    ts = jd / "timeseries.parquet"
    ts.write_bytes(ts.read_bytes()[:100])  # truncated: the job is corrupt, to be rerun

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(launch, "_run_loky", interrupted)
    res = _run(out, case=sw)
    assert res.exit_code == 130, res.output
    assert "interrupted (SIGINT)" in res.output and "Traceback" not in res.output
    summary = pd.read_parquet(out / "two" / "summary.parquet")
    assert sorted(summary["status"]) == ["missing", "ok"]  # the damaged job is not tabled as ok


def test_reuse_stale_on_a_truncated_old_format_job_is_reported_not_a_traceback(tmp_path):
    """Item 10: `--reuse-stale` on a job of the format before manifests with a truncated product
    raised ArrowInvalid; its row is now 'missing' with the reason and the run exits 1."""
    out = tmp_path / "out"
    assert _run(out).exit_code == 0
    (jd,) = _job_dirs(out)
    st = json.loads((jd / "status.json").read_text())
    old = {k: v for k, v in st.items() if k not in ("products", "solver_hash", "app_hash")}
    (jd / "status.json").write_text(json.dumps(old))
    ts = jd / "timeseries.parquet"
    ts.write_bytes(ts.read_bytes()[:100])
    res = _run(out, "--reuse-stale")
    assert res.exit_code == 1, res.output
    assert "products corrupt or unreadable" in res.output and "Traceback" not in res.output


def test_plot_of_a_truncated_flow_file_is_one_line_exit_2(tmp_path):
    """Item 2: a truncated flow.npz made `moorsweep plot` print a traceback."""
    out = tmp_path / "out"
    cfd = ["--set", "hydro.model=cfd", "--set", "cfd.cells_per_d=6", "--set", "cfd.length_d=14",
           "--set", "cfd.width_d=8", "--set", "cfd.body_x_d=4", "--set", "solver.duration=4",
           "--set", "solver.output_dt=0.1", "--set", "analysis.window=null", "--set", "cfd.snapshot_dt=1"]
    res = runner.invoke(app, ["run", str(CONFIGS / "paper.yaml"), "--out", str(out), *cfd])
    assert res.exit_code == 0, res.output
    (jd,) = _job_dirs(out)
    f = jd / "flow.npz"
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    res = runner.invoke(app, ["plot", str(out / "paper")])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "damaged flow snapshots" in lines[0] and str(f) in lines[0], res.output


# ---- items 15, 18: shared and linked job folders -------------------------------------------------


def test_tables_wait_for_a_job_another_run_is_computing_again(tmp_path):
    """Item 15: sweep A with --force recomputes a job that sweep B shares; B found its status gone
    (A removes it first, under the job's lock), marked the complete job 'missing' and exited 1.
    B's tables now wait for the job's lock and read A's new result."""
    import threading
    import time

    from moorsweep.app.sweep import load_plan
    from moorsweep.app.tables import assemble
    from moorsweep.app.workspace import job_lock

    sw, out = _two_jobs(tmp_path), tmp_path / "out"
    assert _run(out, case=sw).exit_code == 0
    plan = load_plan(sw, {"solver.duration": 20, "analysis.window": [10, 20]})
    jd = out / ".jobs" / plan.jobs[0].case_id
    status = (jd / "status.json").read_bytes()
    taken = threading.Event()

    def other_run():  # what run_job of sweep A does: lock, remove the status, compute, write a new one
        with job_lock(jd):
            (jd / "status.json").unlink()
            taken.set()
            time.sleep(1.0)
            (jd / "status.json").write_bytes(status)

    t = threading.Thread(target=other_run)
    t.start()
    taken.wait(10)
    summary = assemble(plan, out)
    t.join()
    assert list(summary["status"]) == ["ok", "ok"], summary[["case_id", "status", "error"]]


def test_symlinked_job_folder_is_refused_and_its_target_untouched(tmp_path):
    """Item 18: a job folder that is a symbolic link made the run write into the link's target and
    delete files there; it is now refused (one line, exit 2) and the target left as it was."""
    import os

    out = tmp_path / "out"
    assert _run(out).exit_code == 0
    (jd,) = _job_dirs(out)
    target = tmp_path / "elsewhere"
    jd.rename(target)
    (target / "keep.txt").write_text("mine")
    os.symlink(target, jd)
    before = {p.name: p.stat().st_mtime_ns for p in target.iterdir()}
    res = _run(out, "--force")
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip() and not ln.startswith("note:")]
    assert len(lines) == 1 and "a job folder is a symbolic link" in lines[0], res.output
    assert {p.name: p.stat().st_mtime_ns for p in target.iterdir()} == before


# ---- item 22: the flow snapshots in the memory and disk check -------------------------------------


def test_cfd_snapshots_count_in_the_output_limit(tmp_path):
    """Item 22: the flow snapshots were left out of the memory/disk check: cfd.snapshot_dt 0.25 over
    10^6 s (about 1.3 TB of frames at D/dx 24) was accepted."""
    line = _refused([str(CONFIGS / "paper.yaml"), "--set", "hydro.model=cfd", "--set", "cfd.snapshot_dt=0.25",
                     "--set", "solver.duration=1e6", "--dry-run"], tmp_path / "out")
    assert "cfd.snapshot_dt: the run would hold 1.25e+03 GiB of flow snapshots" in line, line


def test_flow_frame_estimate_bounds_a_real_frame(cfd_runs):
    """Item 22: the estimate of one flow frame (sweep._flow_frame_bytes) uses the solver's snapshot
    window and float16 fields, and bounds a real frame from above by at most one point a side."""
    from moorsweep.app.config import Case
    from moorsweep.app.sweep import FLOW_FIELDS, FLOW_VALUE_BYTES, SNAPSHOT_WINDOW_D, _flow_frame_bytes
    from moorsweep.cfd import CFDSettings
    from moorsweep.cfd.snapshots import read_snapshots

    assert SNAPSHOT_WINDOW_D == CFDSettings().snapshot_window_d
    case, clean, _ = cfd_runs
    sn = read_snapshots(clean / "flow.npz")  # widened to float32 on reading
    with np.load(clean / "flow.npz") as z:
        assert z["vorticity"].dtype.itemsize == FLOW_VALUE_BYTES  # stored (and kept in memory) as float16
    nx, ny = sn["vorticity"].shape[1:]
    real = nx * ny * FLOW_FIELDS * FLOW_VALUE_BYTES
    est = _flow_frame_bytes(Case.model_validate(case))
    assert real <= est <= (nx + 2) * (ny + 2) * FLOW_FIELDS * FLOW_VALUE_BYTES, (real, est)


# ---- item 24: what a sweep's case: may name ------------------------------------------------------


@pytest.mark.parametrize("target", ["/etc/passwd", "/dev/zero", "notes.txt"])
def test_case_key_names_only_yaml_files(target, tmp_path):
    """Item 24: a sweep's case: could be any path, and the errors echoed that file's lines (every
    line of /etc/shadow, as root); it must name a .yaml or .yml file, and nothing of it is read."""
    f = tmp_path / "s.yaml"
    f.write_text(f"case: {target}\nsweep: {{params: {{cable.length: [12.0]}}}}\n")
    line = _refused([str(f)], tmp_path / "out")
    assert line == f"{f}: case: must name a case file ending in .yaml or .yml, or be a mapping (got {target!r})"


# ---- item 20: loky workers of a killed run ---------------------------------------------------------


def _procs() -> dict[int, tuple[int, bytes]]:
    """pid -> (parent pid, command line) of every process."""
    out = {}
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                out[int(p.name)] = (int((p / "stat").read_text().rsplit(")", 1)[1].split()[1]), (p / "cmdline").read_bytes())
            except (OSError, ValueError):
                continue
    return out


def _children(pid: int) -> list[int]:
    """The loky workers of the run ``pid``: its children started by loky, or those its worker server
    (a multiprocessing forkserver child, moorsweep.app.workers) forked."""
    procs = _procs()
    servers = {c for c, (pp, cmd) in procs.items() if pp == pid and b"multiprocessing.forkserver" in cmd}
    return [c for c, (pp, cmd) in procs.items() if (pp == pid and b"popen_loky" in cmd) or pp in servers]


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")
def test_loky_workers_end_when_the_run_is_killed(tmp_path):
    """Item 20: after a SIGKILL of the main process only, the loky workers went on running and
    writing for about 5 minutes.  They now end within seconds (measured 2 s: a 0.5 s poll, plus a
    compiled flow step that holds the GIL) and nothing more is written."""
    import os
    import signal
    import subprocess
    import sys
    import time

    sw = tmp_path / "two.yaml"
    sw.write_text(f"name: two\ncase: {CONFIGS / 'paper.yaml'}\n"
                  "set: {hydro.model: cfd, cfd.cells_per_d: 6, cfd.length_d: 14, cfd.width_d: 8, cfd.body_x_d: 4, "
                  "solver.duration: 60, solver.output_dt: 0.1, analysis.window: null, cfd.snapshot_dt: 1, "
                  "cfd.checkpoint_dt: 1}\nsweep: {params: {current.velocity: [0.07, 0.0809]}}\n")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "moorsweep", "run", str(sw), "-o", str(out), "-j", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    try:
        t0 = time.monotonic()
        while len(list((out / ".jobs").glob("*/progress.json"))) < 2:  # both workers are computing
            assert proc.poll() is None and time.monotonic() - t0 < 120
            time.sleep(0.1)
        workers = _children(proc.pid)
        assert len(workers) == 2, workers
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    t0 = time.monotonic()
    while any(Path(f"/proc/{w}").exists() for w in workers):
        assert time.monotonic() - t0 < 15, "loky workers still running after the run was killed"
        time.sleep(0.1)
    files = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    time.sleep(2.0)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == files  # nothing more written
    assert not os.path.exists(out / "two" / "summary.parquet")
