"""Long tables (``dataset.format: long``) with a row of units under the names, as pyvisco's
and many instruments' exports have, and names told apart by case alone (``t``, ``T``)."""

from __future__ import annotations

import numpy as np
import pytest

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.long_table import read_long_table

COLUMNS = {"time": "t", "modulus": "E_relax", "temperature": "T", "segment": "Set"}


def _write(tmp_path, text, encoding="utf-8"):
    path = tmp_path / "long.csv"
    path.write_bytes(text.encode(encoding))
    return path


def test_units_row_gives_the_units_and_case_tells_t_from_T(tmp_path):
    path = _write(
        tmp_path,
        "t,E_relax,T,Set\nmin,GPa,°C,-\n1,2.0,25.0,0\n2,1.5,25.1,0\n1,1.0,40.0,1\n3,0.5,40.2,1\n",
    )
    segments = read_long_table(path, COLUMNS)
    assert [s.metadata["segment_id"] for s in segments] == ["0", "1"]
    first = segments[0]
    np.testing.assert_allclose(first.time_s, [60.0, 120.0])  # min -> s
    np.testing.assert_allclose(first.modulus_MPa, [2000.0, 1500.0])  # GPa -> MPa
    np.testing.assert_allclose(first.temperature_C, [25.0, 25.1])
    np.testing.assert_array_equal(first.rows, [3, 4])  # file lines: names, units, then data


def test_a_table_without_units_row_still_needs_its_units(tmp_path):
    path = _write(tmp_path, "t,E_relax,T,Set\n1,2.0,25.0,0\n2,1.5,25.1,0\n")
    with pytest.raises(InputError, match="no unit"):
        read_long_table(path, COLUMNS)
    units = {"time": "s", "modulus": "MPa", "temperature": "degC"}
    assert read_long_table(path, COLUMNS, units)[0].time_s.tolist() == [1.0, 2.0]


def test_units_row_disagreeing_with_the_header_is_one_line_naming_row_and_column(tmp_path):
    path = _write(tmp_path, "t [s],E_relax,T,Set\nmin,MPa,°C,-\n1,2.0,25.0,0\n2,1.5,25.1,0\n")
    with pytest.raises(InputError) as info:
        read_long_table(path, COLUMNS)
    message = str(info.value)
    assert "\n" not in message
    assert "long.csv" in message and "row 2, column 1" in message and "'min'" in message


def test_units_row_of_the_wrong_width_is_refused_with_its_row(tmp_path):
    path = _write(tmp_path, "t,E_relax,T,Set\ns,MPa,°C\n1,2.0,25.0,0\n")
    with pytest.raises(InputError, match="units row has 3 fields where the header has 4"):
        read_long_table(path, COLUMNS)
