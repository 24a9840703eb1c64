"""Legacy Excel (.xls) instrument exports: written here with xlwt (a test-only pin in
requirements.txt; the workflow reads .xls with python-calamine), read through
smpvisco.identification.formats.role_table.read_table and through a frequency-sweep dataset config,
against the same sweeps read from their CSV files."""

from pathlib import Path

import numpy as np
import pytest

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.by_format import ingest_by_format
from smpvisco.identification.formats.role_table import read_table
from smpvisco.identification.shift.by_format import shift_by_format

xlwt = pytest.importorskip("xlwt")

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = ROOT / "data/raw/virtual_nafion_sweeps"
INGEST = {"temperature_tolerance_C": 1.0}


def write_xls(csv_path: Path, xls_path: Path) -> None:
    """The CSV's table on sheet "Data" under a title block, as instrument software writes
    it, with an "Info" sheet first (so the reader must be told the sheet)."""
    table = read_table(csv_path)
    book = xlwt.Workbook()
    info = book.add_sheet("Info")
    info.write(0, 0, "instrument")
    info.write(0, 1, "virtual DMA")
    sheet = book.add_sheet("Data")
    sheet.write(0, 0, "Frequency sweep export")
    sheet.write(1, 0, f"Sample: {csv_path.stem}")
    for col, name in enumerate(table.columns):
        sheet.write(3, col, f"{name} [{table.units[name]}]")
        for row, value in enumerate(table.columns[name]):
            sheet.write(4 + row, col, float(value))
    book.save(str(xls_path))


def test_read_table_reads_an_xls_like_its_csv(tmp_path):
    csv = SWEEPS / "sweep_06_160C.csv"
    path = tmp_path / "sweep.xls"
    write_xls(csv, path)
    from_xls = read_table(path, sheet="Data")
    from_csv = read_table(csv)
    assert list(from_xls.columns) == list(from_csv.columns)
    assert from_xls.units == from_csv.units
    for name in from_csv.columns:
        np.testing.assert_array_equal(
            from_xls.columns[name].astype(float), from_csv.columns[name].astype(float)
        )
    assert from_xls.rows[0] == 5  # spreadsheet row of the first value, for error messages


def test_frequency_dataset_of_xls_files_shifts_like_the_csvs(tmp_path):
    csv_files = sorted(SWEEPS.glob("*.csv"))
    for csv in csv_files:
        write_xls(csv, tmp_path / f"{csv.stem}.xls")
    dataset = {"format": "frequency", "path": str(tmp_path), "pattern": "*.xls", "sheet": "Data"}
    xls_files = sorted(str(p) for p in tmp_path.glob("*.xls"))
    from_xls, _ = ingest_by_format(xls_files, dataset, INGEST)
    from_csv, _ = ingest_by_format(
        [str(p) for p in csv_files], {**dataset, "pattern": "*.csv", "sheet": None}, INGEST
    )
    np.testing.assert_array_equal(from_xls["storage_MPa"], from_csv["storage_MPa"])
    options = {"T_ref": 160.0, "selected_fit": "best"}
    shifted_xls = shift_by_format(from_xls, "frequency", options)
    shifted_csv = shift_by_format(from_csv, "frequency", options)
    # the same numbers in, the same arithmetic: identical shift factors
    np.testing.assert_array_equal(
        shifted_xls["factors"]["log10_aT"], shifted_csv["factors"]["log10_aT"]
    )
    assert len(shifted_xls["factors"]) == len(csv_files) == 26


def test_an_xls_without_the_named_sheet_is_refused(tmp_path):
    path = tmp_path / "sweep.xls"
    write_xls(SWEEPS / "sweep_06_160C.csv", path)
    with pytest.raises(InputError, match="cannot read the spreadsheet"):
        read_table(path, sheet="Results")


@pytest.mark.parametrize("suffix", [".xls", ".xlsx"])
def test_a_file_that_is_no_spreadsheet_is_refused_by_name(tmp_path, suffix):
    # a CSV saved under a spreadsheet suffix: each engine has its own exception type
    path = tmp_path / f"sweep{suffix}"
    path.write_text("frequency [Hz],storage [MPa]\n1,2\n")
    with pytest.raises(InputError, match=f"sweep\\{suffix}.*cannot read the spreadsheet"):
        read_table(path)
