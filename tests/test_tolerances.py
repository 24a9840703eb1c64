import json

import pytest

from smpvisco.analysis.checks.tolerances import evaluate, format_table, load_checks, read_metric
from smpvisco.core.errors import InputError

CHECKS = """
checks:
  - {name: a, file: m.json, key: x.y, kind: correctness, source: truth, target: 1.0,
     tolerance: 0.1, mode: abs, why: test}
  - {name: b, file: m.json, key: z, kind: stability, source: baseline, target: 2.0,
     tolerance: 0.01, mode: rel, why: test}
  - {name: c, file: m.json, key: missing, kind: correctness, source: truth, target: 0,
     tolerance: 0, mode: max, why: test, configurations: [default]}
"""


def test_checks_pass_fail_and_missing(tmp_path):
    (tmp_path / "t.yaml").write_text(CHECKS)
    (tmp_path / "m.json").write_text(json.dumps({"x": {"y": 1.05}, "z": 2.1}))
    frame = evaluate(load_checks(tmp_path / "t.yaml"), root=tmp_path)
    assert list(frame["pass"]) == [True, False, False]  # b is 5 % off; c is missing
    assert "1 passed, 1 failed, 1 not applicable" in format_table(frame)  # c: n/a, not FAIL


def test_configuration_filter(tmp_path):
    (tmp_path / "t.yaml").write_text(CHECKS)
    assert [c.name for c in load_checks(tmp_path / "t.yaml", "ci")] == ["a", "b"]


def test_bad_mode_names_the_entry(tmp_path):
    (tmp_path / "t.yaml").write_text(CHECKS.replace("mode: rel", "mode: within"))
    with pytest.raises(InputError, match=r"checks\[1\]\.mode"):
        load_checks(tmp_path / "t.yaml")


def test_read_metric_list_index(tmp_path):
    (tmp_path / "m.json").write_text(json.dumps({"v": [3.0, 4.0]}))
    assert read_metric(tmp_path, "m.json", "v.1") == 4.0
    assert read_metric(tmp_path, "m.json", "v.5") is None


def test_stage_defaults_to_identification_and_filters(tmp_path):
    text = CHECKS.replace("why: test}", "why: test, stage: membrane}", 1)
    (tmp_path / "t.yaml").write_text(text)
    assert [c.name for c in load_checks(tmp_path / "t.yaml", stages=[])] == ["b", "c"]
    assert len(load_checks(tmp_path / "t.yaml", stages=["membrane"])) == 3


def test_bad_entries_name_file_and_key(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text(CHECKS.replace("target: 2.0", "target: two"))
    with pytest.raises(InputError, match=r"t\.yaml:checks\[1\]\.target: expected number"):
        load_checks(path)
    path.write_text(CHECKS.replace("why: test}", "why: test, stage: fe}", 1))
    with pytest.raises(InputError, match=r"checks\[0\]\.stage: must be one of"):
        load_checks(path)
    path.write_text(CHECKS.replace("tolerance: 0.1,", "tolerance: 0.1, band: 2,"))
    with pytest.raises(InputError, match=r"checks\[0\]\.band: key not allowed"):
        load_checks(path)


def test_shipped_checks_load():
    checks = load_checks("tests/tolerances.yaml")
    assert checks and len({c.name for c in checks}) == len(checks)  # names are unique
