"""The bad-input corpus of the table formats, the instrument layouts and the config file.

The companion of ``tests/test_corpus.py`` (segments and long tables) for the other readers:
frequency sweeps (four shipped sweeps, 190..172 degC), a master curve with its shift factors
(the shipped virtual WLF master curve), instrument exports written from the same sweeps by
``tests/helpers/instrument_fixtures.py``, and the config file itself.  Each case changes one thing
and states one outcome: a bad case is refused by what a run checks before its first job,
with the file (its raw path) or the config key, the row or column, and the problem on the
first line of the error; a legitimate case gives the same ingested data as the clean base,
hence the same card.  The table is ``tests/corpus/README.md`` (second part).
"""

from __future__ import annotations

import copy
import re
from pathlib import Path

import numpy as np
import pytest
from helpers import corpus as seg_corpus
from helpers.formats_corpus import (
    BAD,
    FREQ,
    FREQ_HEADER_LINE,
    GOOD,
    SCHEMA,
    SEG,
    SEG_BAD,
    SEG_GOOD,
    SWEEP_FILES,
    base_dataset,
    params,
    use,
)
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from smpvisco.core.config_rules import schema_error_line
from smpvisco.core.errors import InputError


@pytest.fixture(scope="module")
def seg_reference(tmp_path_factory):
    work, config = seg_corpus.base_dataset(tmp_path_factory.mktemp("seg"))
    return seg_corpus.checks_before_first_job(work, config)[1]


@pytest.mark.parametrize("case", params(SEG_BAD))
def test_bad_segment_input_is_refused_on_the_first_line(tmp_path, case):
    work, config = seg_corpus.base_dataset(tmp_path)
    case.mutate(work, config)
    with pytest.raises(InputError) as err:
        seg_corpus.checks_before_first_job(work, config, config_changed=False)
    first = str(err.value).splitlines()[0]
    assert re.search(case.problem, first) and case.where in first, first
    raw = work / ("long.csv" if case.kind == "long" else SEG)
    assert str(raw) in first, first  # the raw file, not results/segments/segments.csv


@pytest.mark.parametrize("case", params(SEG_GOOD))
def test_legitimate_segment_variant_gives_the_same_segments(tmp_path, case, seg_reference):
    work, config = seg_corpus.base_dataset(tmp_path)
    case.mutate(work, config)
    _, frame = seg_corpus.checks_before_first_job(work, config, config_changed=False)
    a, b = seg_corpus.segment_only(frame), seg_corpus.segment_only(seg_reference)
    assert list(a["segment"]) == list(b["segment"])
    for column in ("temperature_C", "time_s", "modulus_MPa"):
        np.testing.assert_allclose(a[column], b[column], rtol=1e-12)  # as tests/test_corpus.py


def _read(config) -> dict:
    """What a run checks before its first job, and the data it ingests."""
    from smpvisco.analysis.checks.inputs import validate_run_inputs
    from smpvisco.core.config_rules import check_config
    from smpvisco.identification.formats.by_format import ingest_by_format
    from smpvisco.identification.formats.shift_factors import read_shift_factors

    check_config(config)  # the paths, before the files are listed as inputs.smk lists them
    dataset = config["dataset"]
    source = Path(dataset["path"])
    files = [source] if source.is_file() else sorted(source.glob(dataset.get("pattern", "*")))
    validate_run_inputs(config, [str(f) for f in files])
    frame, report = ingest_by_format([str(f) for f in files], dataset, config["ingest"])
    out = {"frame": frame, "report": report}
    if dataset.get("shift_factors"):
        out["shift"] = read_shift_factors(dataset["shift_factors"], dataset.get("columns"))
    return out


def _run(work, config, kind, changed=True):
    if kind == "config_file":
        from smpvisco.core.config_file import read_config_file

        config = read_config_file(work / "run.yaml")
    if changed:
        validate(config, schema=str(SCHEMA))
    return _read(config)


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    out = {}
    for kind in ("frequency", "master"):
        work, config = base_dataset(tmp_path_factory.mktemp(kind))
        use(kind)(work, config)
        out[kind] = _read(config)
    return out


@pytest.mark.parametrize("case", params(BAD))
def test_bad_input_is_refused_on_the_first_line(tmp_path, case):
    work, config = base_dataset(tmp_path)
    original = copy.deepcopy(config)
    case.mutate(work, config)
    with pytest.raises((InputError, WorkflowError)) as err:
        _run(work, config, case.kind, config != original)
    if isinstance(err.value, WorkflowError):
        first = schema_error_line(err.value)
    else:
        first = str(err.value).splitlines()[0]
    assert len(first) < 400, first
    assert re.search(case.problem, first), first
    assert case.where in first, first
    if isinstance(err.value, InputError):
        assert str(work) in first or first.startswith("config"), first


def _values(data, kind):
    frame = data["frame"]
    if kind == "frequency":
        frame = frame.sort_values(["temperature_C", "omega_rad_s"], ignore_index=True)
        return {
            c: frame[c].to_numpy()
            for c in ("temperature_C", "omega_rad_s", "storage_MPa", "loss_MPa")
        }
    out = {c: frame[c].to_numpy() for c in ("time_s", "modulus_MPa")}
    shift = data["shift"]
    out.update({c: shift[c].to_numpy() for c in ("temperature_C", "log10_aT")})
    return out


@pytest.mark.parametrize("case", params(GOOD))
def test_legitimate_variant_gives_the_same_data(tmp_path, case, references):
    work, config = base_dataset(tmp_path)
    original = copy.deepcopy(config)
    case.mutate(work, config)
    data = _run(work, config, case.kind, config != original)
    got, want = _values(data, case.kind), _values(references[case.kind], case.kind)
    for column, expected in want.items():
        # unit conversions (x 2 pi, x 1e-6, + 273.15, |E*| from E' and E'') round at the
        # last digits; 1e-12 is far above that and far below any physical change
        np.testing.assert_allclose(got[column], expected, rtol=1e-12, atol=1e-12, err_msg=column)


def test_corpus_table_lists_every_case():
    table = (Path(__file__).parent / "corpus" / "README.md").read_text()
    part = table.split("## Table formats, instrument layouts and the config file", 1)[1]
    listed = re.findall(r"^\| (bad|good) \| (\w+) \| (.+?) \|", part, flags=re.M)
    assert [(k, n) for k, _, n in listed] == [("bad", c.name) for c in SEG_BAD + BAD] + [
        ("good", c.name) for c in SEG_GOOD + GOOD
    ]


# --------------------------------------------------------------------------- one modulus
# E' alone, E'' alone or |E*| alone (many literature datasets): read, the other channels
# NaN, the channels measured in the ingest report. The identification of one channel is
# tested in tests/test_storage_only.py and tests/test_one_modulus_alone.py.
ONE_CHANNEL = {
    "storage": ("storage_modulus [MPa]", 2, "storage_MPa"),
    "loss": ("loss_modulus [MPa]", 3, "loss_MPa"),
    "complex": ("complex_modulus [MPa]", None, "complex_MPa"),
}


def _keep_one_channel(work, channel):
    name = ONE_CHANNEL[channel][0]
    for file in SWEEP_FILES:
        lines = (work / "sweeps" / file).read_text().splitlines()
        k = FREQ_HEADER_LINE - 1
        lines[k] = f"frequency [Hz],temperature [degC],{name}"
        for j in range(k + 1, len(lines)):
            f, T, e1, e2, _ = lines[j].split(",")
            value = {"storage": e1, "loss": e2}.get(channel) or repr(
                float(np.hypot(float(e1), float(e2)))
            )
            lines[j] = f"{f},{T},{value}"
        (work / "sweeps" / file).write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("channel", ["storage", "loss", "complex"])
def test_one_modulus_alone_is_read_with_the_others_nan(tmp_path, channel, references):
    work, config = base_dataset(tmp_path)
    _, column, out = ONE_CHANNEL[channel]
    _keep_one_channel(work, channel)
    data = _read(config)
    frame, want = data["frame"], references["frequency"]["frame"]
    frame = frame.sort_values(["temperature_C", "omega_rad_s"], ignore_index=True)
    want = want.sort_values(["temperature_C", "omega_rad_s"], ignore_index=True)
    expected = np.hypot(want["storage_MPa"], want["loss_MPa"]) if column is None else want[out]
    np.testing.assert_allclose(frame[out], expected, rtol=1e-12)
    missing = [c for c in ("storage_MPa", "loss_MPa") if c != out]
    assert all(frame[c].isna().all() for c in missing)
    assert {layout["channels"][0] for layout in data["report"]["files"].values()} == {channel}


def test_a_folder_of_22_bad_files_gives_one_line_per_file(tmp_path):
    """22 sweeps, each with a text cell in another row: one line per file, each naming its
    file and row (what a user fixes file by file)."""
    work, config = base_dataset(tmp_path)
    source = (work / FREQ).read_text().splitlines()
    for n in SWEEP_FILES:
        (work / "sweeps" / n).unlink()
    for k in range(22):
        lines = list(source)
        cells = lines[7 + k % 16].split(",")
        cells[2] = "n/a"
        lines[7 + k % 16] = ",".join(cells)
        (work / "sweeps" / f"bad_{k:02d}.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as err:
        _read(config)
    lines = str(err.value).splitlines()
    assert len(lines) == 22, lines
    for k, line in enumerate(lines):
        assert f"bad_{k:02d}.csv:row {8 + k % 16}" in line and "non-numeric" in line, line
