import hashlib
import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from smpvisco.core.io import atomic_path, atomic_write_json
from smpvisco.core.provenance import pipeline_step, sha256_file


class _Named(list):
    def __init__(self, items, **named):
        super().__init__(items)
        for k, v in named.items():
            setattr(self, k, v)

    def keys(self):
        return [k for k in vars(self)]

    def __getitem__(self, key):
        return getattr(self, key) if isinstance(key, str) else list.__getitem__(self, key)


def _fake_snakemake(tmp_path, params):
    inp = tmp_path / "in.txt"
    inp.write_text("input")
    out = tmp_path / "out.txt"
    prov = tmp_path / "prov.json"
    return SimpleNamespace(
        rule="demo",
        input=_Named([str(inp)]),
        output=_Named([str(out), str(prov)], provenance=str(prov)),
        params=_Named([], **params),
        log=[str(tmp_path / "demo.log")],
    )


def test_record_has_checksums_and_params(tmp_path):
    smk = _fake_snakemake(tmp_path, {"section": {"n": 3}})
    with pipeline_step(smk):
        (tmp_path / "out.txt").write_text("result")
    record = json.loads((tmp_path / "prov.json").read_text())
    assert record["outputs"] == {str(tmp_path / "out.txt"): hashlib.sha256(b"result").hexdigest()}
    assert record["inputs"][str(tmp_path / "in.txt")] == sha256_file(tmp_path / "in.txt")
    assert record["params"] == {"section": {"n": 3}}
    assert "numpy" in record["packages"]


def test_failed_step_writes_no_record(tmp_path):
    smk = _fake_snakemake(tmp_path, {})
    with pytest.raises(RuntimeError), pipeline_step(smk):
        raise RuntimeError("boom")
    assert not (tmp_path / "prov.json").exists()


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "a.json"
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
    atomic_write_json(target, {"x": 1})
    assert json.loads(target.read_text()) == {"x": 1}


def test_manifest_separates_current_from_stale_records(tmp_path):
    from smpvisco.core.provenance import run_manifest

    (tmp_path / "a.txt").write_text("a")
    (tmp_path / "b.txt").write_text("b")
    records = [
        {"rule": "first", "outputs": {"a.txt": hashlib.sha256(b"a").hexdigest()}},
        {"rule": "second", "outputs": {"b.txt": hashlib.sha256(b"old").hexdigest()}},
        {"rule": "third", "outputs": {"gone.txt": "0" * 64}},
    ]
    manifest = run_manifest(records, root=tmp_path)
    assert [r["rule"] for r in manifest["records"]] == ["first"]
    assert manifest["stale"] == ["second", "third"]


def test_code_digest_follows_imports_transitively(tmp_path):
    from smpvisco.core.provenance import code_digest

    pkg = tmp_path / "smpvisco"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from smpvisco.sub import b\n")
    (pkg / "sub" / "b.py").write_text("import smpvisco.c\n")
    (pkg / "c.py").write_text("X = 1\n")
    (pkg / "unused.py").write_text("Y = 1\n")
    script = tmp_path / "script.py"
    script.write_text("from smpvisco.a import something\n")
    first = code_digest(script, pkg)
    (pkg / "unused.py").write_text("Y = 2\n")
    assert code_digest(script, pkg) == first  # not imported: no rerun
    (pkg / "c.py").write_text("X = 2\n")
    assert code_digest(script, pkg) != first  # imported through a -> sub.b -> c


@pytest.fixture
def imports_file(tmp_path, monkeypatch):
    """The imports kept between processes (provenance._stored_imports) in a file of
    tmp_path, read afresh as by a new process; the package's own file is read again after."""
    from smpvisco.core import provenance

    path = tmp_path / "__pycache__" / "code_imports.json"
    monkeypatch.setattr(provenance, "_imports_path", lambda: path)
    monkeypatch.setattr(provenance, "_used_imports", set())
    monkeypatch.setattr(provenance, "_unsaved_imports", set())
    provenance._stored_imports.cache_clear()
    yield path
    provenance._stored_imports.cache_clear()


def test_kept_imports_are_the_parsed_ones_and_a_bad_file_is_parsed_again(imports_file):
    from smpvisco.core import provenance

    script = Path(__file__).resolve().parents[1] / "scripts" / "simulate_membrane.py"
    files = provenance.code_files(script)
    kept = json.loads(imports_file.read_text())["imports"]
    assert len(kept) == len(files)  # one entry per file read, the script's too
    for path in files:
        text = path.read_text()
        key = hashlib.sha256(text.encode()).hexdigest()
        assert kept[key] == sorted(provenance._imports_in_source(text, str(path)))
    # a new process reads the file and finds the same files; an entry is keyed on the text,
    # so an entry written under another module's text is never read for this one
    provenance._stored_imports.cache_clear()
    assert provenance.code_files(script) == files
    for bad in ("{not json", json.dumps({"version": 0, "imports": {}}), json.dumps([1])):
        imports_file.write_text(bad)
        provenance._stored_imports.cache_clear()
        assert provenance.code_files(script) == files
    wrong = {key: ["smpvisco.nothing"] for key in kept}
    imports_file.write_text(json.dumps({"version": 1, "imports": wrong}))
    provenance._stored_imports.cache_clear()
    assert provenance.code_files(script) == [script]  # the file is trusted on its key


def _covered(script: str) -> set[str]:
    from smpvisco.core.provenance import _package_root, code_files

    root = _package_root()
    repo = Path(__file__).resolve().parents[1]
    files = code_files(repo / "scripts" / f"{script}.py")
    return {p.relative_to(root).as_posix() for p in files if p.is_relative_to(root)}


def test_installed_digest_covers_the_science_a_simulation_calls():
    # Regression: after the move into layer folders the default package root pointed at
    # core/, and every digest silently shrank to the core modules.
    covered = _covered("simulate_protocol")
    assert {"mechanics/material.py", "mechanics/uniaxial.py", "identification/prony.py"} <= covered


def test_plotting_and_recovery_metrics_stay_out_of_the_simulations():
    # The code digest decides what reruns: a plot label must not rerun the strip
    # simulations, and a strip recovery metric must not rerun the FE membrane.
    for script in ("simulate_protocol", "study_prony_terms", "simulate_membrane"):
        assert not {p for p in _covered(script) if p.startswith("reporting/")}, script
    assert not {p for p in _covered("simulate_membrane") if p.startswith("analysis/")}
    assert "reporting/recovery_plots.py" in _covered("plot_fig4")


def test_bad_input_is_one_line_on_the_console_and_a_traceback_in_the_log(tmp_path, capsys):
    from smpvisco.core.errors import InputError

    smk = _fake_snakemake(tmp_path, {})
    with pytest.raises(SystemExit) as exit_info, pipeline_step(smk):
        raise InputError("raw/a.csv", "non-numeric value 'x' in column 'stress'", "row 12")
    assert exit_info.value.code == 1
    console = capsys.readouterr().err.splitlines()
    assert console[0] == "InputError: raw/a.csv:row 12: non-numeric value 'x' in column 'stress'"
    assert sum("raw/a.csv:row 12" in line for line in console) == 1
    assert not any("Traceback" in line for line in console)
    log = (tmp_path / "demo.log").read_text()
    assert "Traceback" in log and "raw/a.csv:row 12" in log
    assert not (tmp_path / "prov.json").exists()


def test_records_carry_no_clock_and_timings_go_to_the_log_folder(tmp_path):
    from smpvisco.core.provenance import add_timings

    smk = _fake_snakemake(tmp_path, {})
    with pipeline_step(smk):
        (tmp_path / "out.txt").write_text("result")
        add_timings(solve_s=1.5)
    first = (tmp_path / "prov.json").read_bytes()
    timing = json.loads((tmp_path / "timings" / "prov.json").read_text())
    assert timing["solve_s"] == 1.5 and timing["wall_time_s"] >= 0
    with pipeline_step(smk):
        (tmp_path / "out.txt").write_text("result")
    assert (tmp_path / "prov.json").read_bytes() == first  # byte-identical on a rerun
    assert "solve_s" not in json.loads((tmp_path / "timings" / "prov.json").read_text())


def test_failed_run_marks_the_previous_manifest_stale(tmp_path):
    from smpvisco.core.provenance import mark_manifest_stale, run_manifest

    (tmp_path / "a.txt").write_text("a")
    records = [{"rule": "first", "outputs": {"a.txt": hashlib.sha256(b"a").hexdigest()}}]
    manifest = run_manifest(records, root=tmp_path)
    assert manifest["status"] == "current" and len(manifest["run"]) == 16
    assert run_manifest(records, root=tmp_path)["run"] == manifest["run"]
    path = tmp_path / "manifest.json"
    assert not mark_manifest_stale(path, "failed")
    atomic_write_json(path, manifest)
    assert mark_manifest_stale(path, "a later run failed")
    marked = json.loads(path.read_text())
    assert marked["status"] == "stale" and manifest["run"] in marked["stale_reason"]


def test_partial_files_and_stale_locks_are_cleared_only_without_a_live_run(tmp_path):
    import subprocess
    import sys

    from smpvisco.core.io import remove_partial_files
    from smpvisco.core.workdir import claim_workdir, clear_stale_state

    part = tmp_path / "results" / "prony" / ".prony.json.abc.part.json"
    part.parent.mkdir(parents=True)
    part.write_text("{half")
    keep = tmp_path / "results" / "prony" / "prony.json"
    keep.write_text("{}")
    lock = tmp_path / ".snakemake" / "locks" / "0.input.lock"
    lock.parent.mkdir(parents=True)
    lock.write_text("x")
    # Another live process holds the run lock: nothing may be cleared.
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from smpvisco.core.workdir import claim_workdir; "
            f"assert claim_workdir({str(tmp_path)!r}); print('held', flush=True); time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        assert not claim_workdir(tmp_path)
    finally:
        holder.kill()
        holder.wait()
    # The holder died (as under SIGKILL): the kernel released its lock.
    assert claim_workdir(tmp_path)
    removed = clear_stale_state(tmp_path)
    assert set(removed) == {lock, part} and keep.exists()
    assert remove_partial_files(tmp_path / "missing") == []


def test_progress_prints_at_a_modest_rate():
    import io

    from smpvisco.core.progress import ThrottledProgress

    now = [0.0]
    stream = io.StringIO()
    progress = ThrottledProgress(
        "simulate_membrane",
        total_time_s=1000.0,
        interval_s=30.0,
        stream=stream,
        clock=lambda: now[0],
    )
    for step in range(600):  # one step per second of wall time, 10 minutes
        now[0] = float(step + 1)
        progress(
            {
                "step": step,
                "segment": "heat",
                "temperature_C": 50.0,
                "time_s": step,
                "newton_iterations": 2,
            }
        )
    lines = stream.getvalue().splitlines()
    assert len(lines) == 20  # every 30 s, not every step
    assert "step 299 (heat)" in lines[9] and "Newton 2" in lines[9] and "ETA" in lines[9]


def test_code_digest_does_not_depend_on_where_the_package_lies(tmp_path):
    # Regression: files were hashed in the order of their absolute paths, so the same code
    # gave another digest from a copy of the package that sorts on the other side of the
    # scripts folder, and a dry run from such a copy reran everything.
    import shutil

    from smpvisco.core.provenance import _package_root, code_digest

    script = tmp_path / "m" / "validate_inputs.py"  # between the two copies below
    script.parent.mkdir()
    shutil.copy(Path(__file__).resolve().parents[1] / "scripts" / "validate_inputs.py", script)
    for where in ("a", "zz"):
        copy = tmp_path / where / "smpvisco"
        shutil.copytree(_package_root(), copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert code_digest(script, tmp_path / "a" / "smpvisco") == code_digest(
        script, tmp_path / "zz" / "smpvisco"
    )
