"""The config-file check that runs before Snakemake (make check-config / make run): one
line per bad file naming it, the line and the column (smpvisco.core.config_file)."""

from __future__ import annotations

from pathlib import Path

from smpvisco.core.config_file import main, read_config_file

REPO = Path(__file__).resolve().parents[1]


def test_the_shipped_configs_read_as_mappings():
    for path in [REPO / "config.yaml", *sorted((REPO / "tests").glob("config.*.yaml"))]:
        assert isinstance(read_config_file(path), dict), path


def test_the_command_prints_one_line_per_bad_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("dataset:\n  name: x\n  path: [\n")
    listed = tmp_path / "list.yaml"
    listed.write_text("- dataset\n")
    assert main([str(REPO / "config.yaml")]) == 0
    assert main([str(bad), str(listed)]) == 1
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith(f"InputError: {bad}:line 4, column 1: not valid YAML"), lines[0]
    assert lines[1].startswith(f"InputError: {listed}:line 1: the config must be a mapping")
