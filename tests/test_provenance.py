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
