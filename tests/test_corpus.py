"""The bad-input corpus: malformed inputs refused, legitimate variants accepted.

Every case starts from a small valid dataset (three shipped segments, 166..190 degC, their
long-table form, the shipped temperature sweep and truth) and changes one thing.  A bad
case must raise InputError whose FIRST line names the file (or config key), the row or
column, and the problem; a legitimate variant must give the same ingested segments as the
base (to 1e-12 relative: unit conversions round), hence the same material card.
The table of cases is ``tests/corpus/README.md`` (checked against ``BAD`` and ``GOOD``).
``tests/test_reliability.py`` runs a sample of the bad cases through Snakemake (exit
status, nothing written under results/).
"""

from __future__ import annotations

import copy
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers.corpus import BAD, GOOD, base_dataset, checks_before_first_job, segment_only
from snakemake.exceptions import WorkflowError

from smpvisco.core.config_rules import schema_error_line
from smpvisco.core.errors import InputError
from smpvisco.identification import dataset, segments
from smpvisco.identification.formats import long_table
from smpvisco.identification.formats import segments as segment_csv
from smpvisco.identification.formats import table as text_table


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    work, config = base_dataset(tmp_path_factory.mktemp("ref"))
    return checks_before_first_job(work, config)[1]


@pytest.mark.parametrize("case", BAD, ids=[c.name for c in BAD])
def test_bad_input_is_refused_on_the_first_line(tmp_path, case):
    work, config = base_dataset(tmp_path)
    original = copy.deepcopy(config)
    case.mutate(work, config)
    with pytest.raises((InputError, WorkflowError)) as err:
        checks_before_first_job(work, config, config != original)
    if isinstance(err.value, WorkflowError):
        first = schema_error_line(err.value)  # what the Snakefile prints for the schema
    else:
        first = str(err.value).splitlines()[0]
    assert len(first) < 400, first
    assert re.search(case.problem, first), first
    assert case.where in first, first
    if isinstance(err.value, InputError):
        # a file or the config: a path of the work folder, or the config key
        assert str(work) in first or first.startswith("config"), first


# The readers and the resampling work in chunks (CHUNK_ROWS rows; blank and comment lines
# are searched in blocks of _SCAN_BYTES).  With chunks of 29 rows (about 20 per file) and
# blocks of 4093 bytes, so that chunk and block edges fall inside bins and inside lines,
# every file case must be refused with the same message.
FILE_CASES = [c for c in BAD if c.kind in ("segment", "long")]


@pytest.mark.parametrize("case", FILE_CASES, ids=[c.name for c in FILE_CASES])
def test_file_cases_are_refused_alike_with_small_chunks(tmp_path, monkeypatch, case):
    work, config = base_dataset(tmp_path)
    case.mutate(work, config)
    with pytest.raises(InputError) as whole:
        checks_before_first_job(work, config, config_changed=False)
    for module in (text_table, segment_csv, long_table, segments, dataset):
        monkeypatch.setattr(module, "CHUNK_ROWS", 29)
    monkeypatch.setattr(text_table, "_SCAN_BYTES", 4093)
    with pytest.raises(InputError) as chunked:
        checks_before_first_job(work, config, config_changed=False)
    assert str(chunked.value) == str(whole.value)


@pytest.mark.parametrize("case", GOOD, ids=[c.name for c in GOOD])
def test_legitimate_variant_gives_the_same_segments(tmp_path, case, reference):
    work, config = base_dataset(tmp_path)
    original = copy.deepcopy(config)
    case.mutate(work, config)
    _, frame = checks_before_first_job(work, config, config != original)
    a, b = segment_only(frame), segment_only(reference)
    assert list(a["segment"]) == list(b["segment"])
    for column in ("temperature_C", "time_s", "modulus_MPa"):
        # unit conversions (x 60, x 1e-6, ...) round at the last digit; 1e-12 is far above
        # that and far below any physical change
        np.testing.assert_allclose(a[column], b[column], rtol=1e-12)


def test_corpus_table_lists_every_case():
    table = (Path(__file__).parent / "corpus" / "README.md").read_text()
    table = table.split("## Table formats", 1)[0]  # the rest: tests/test_corpus_formats.py
    listed = re.findall(r"^\| (bad|good) \| (\w+) \| (.+?) \|", table, flags=re.M)
    assert [(k, n) for k, _, n in listed] == [("bad", c.name) for c in BAD] + [
        ("good", c.name) for c in GOOD
    ]
    assert len(BAD) >= 40 and len(GOOD) >= 15
    assert pd.Series([c.kind for c in BAD]).nunique() == 4
