"""The export-table layer: encodings, line ends, delimiters, units rows and trailers detected,
and each refusal naming the file line (smpvisco.identification.formats.export_table)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import instrument_fixtures as fx

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.export_table import read_export_table

REPO = Path(__file__).resolve().parents[1]
SWEEPS = sorted((REPO / "data/raw/virtual_nafion_sweeps").glob("*.csv"))[:2]
PYVISCO = REPO / "tests/data/pyvisco"


@pytest.fixture(scope="module")
def sweeps():
    return [fx.read_project_sweep(p) for p in SWEEPS]


@pytest.mark.parametrize(
    "options, encoding, delimiter",
    [
        ({}, "cp1252", "whitespace"),  # latin-1 bytes: 0xB0 for the degree sign
        ({"encoding": "utf-16"}, "utf-16 with BOM", "whitespace"),
        ({"encoding": "utf-16-le"}, "utf-16-le", "whitespace"),  # no BOM: zero bytes
        ({"encoding": "utf-8-sig", "sep": "\t"}, "utf-8 with BOM", "tab"),
        ({"newline": "\r", "sep": "\t", "quote": True}, "cp1252", "tab"),
        ({"newline": "\r\n", "sep": ";"}, "cp1252", ";"),
    ],
)
def test_netzsch_layouts_give_the_same_fields(tmp_path, sweeps, options, encoding, delimiter):
    path = tmp_path / "export.txt"
    path.write_bytes(fx.netzsch_text(sweeps, **options))
    table = read_export_table(path)
    assert table.names == list(fx.NETZSCH_NAMES)
    assert table.units_row == list(fx.NETZSCH_UNITS)
    assert len(table.cells) == sum(s.frequency_Hz.size for s in sweeps)
    # the cells are the numbers as written: E' of the first point of the first sweep
    assert float(table.cells[0][7]) == sweeps[0].storage_MPa[0]
    assert table.rows[0] == 3 and table.layout["trailer_lines"] == 1
    assert (table.layout["encoding"], table.layout["delimiter"]) == (encoding, delimiter)


def test_pyvisco_user_layout_has_a_units_row_and_a_bom():
    table = read_export_table(PYVISCO / "freq_user_raw.csv")
    assert table.names == ["f", "E_stor", "E_loss", "T", "Set"]
    assert table.units_row == ["Hz", "MPa", "MPa", "C", "-"]
    assert table.layout["encoding"] == "utf-8 with BOM" and table.rows[0] == 3
    assert len(table.cells) == 210


def test_header_rows_given_overrides_the_detection(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("time,E\nmin,Pa\n1,2\n2,3\n")
    assert read_export_table(path).units_row == ["min", "Pa"]
    table = read_export_table(path, header_rows=1)  # then the units row is a data row
    assert table.units_row is None and table.cells[0] == ["min", "Pa"] and table.rows[0] == 2


@pytest.mark.parametrize(
    "data, where, problem",
    [
        (b"", "", "empty file"),
        (b"# only a comment\n", "row 1", "no header row"),
        (b"a,b\n1,2\n1\n3,4\n", "row 3", "1 fields where the header has 2"),
        (b"a,b\n1,2\n3,4,5\n", "row 3", "3 fields where the header has 2"),
        (b"a,b\n", "row 1", "no data rows"),
        (b"a,b\x01\n1,2\n", "row 1", "not a text table"),
    ],
)
def test_refusals_name_the_row(tmp_path, data, where, problem):
    path = tmp_path / "t.csv"
    path.write_bytes(data)
    with pytest.raises(InputError) as err:
        read_export_table(path)
    first = str(err.value).splitlines()[0]
    assert first.startswith(str(path)) and where in first and problem in first, first


def test_a_trailer_ends_the_table_but_a_bad_row_inside_does_not(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text("a b\n1 2\n3 4\n]11[SAMPLE-ID_Freq0.1-100_\n")
    assert len(read_export_table(path).cells) == 2
    path.write_text("a b\n1 2\nnote here now\n3 4\n")
    with pytest.raises(InputError, match="row 3"):
        read_export_table(path)
