"""The checks every reader shares (smpvisco.identification.formats.checks): each refuses
with the file, the row and the problem, and passes the clean case."""

from __future__ import annotations

import numpy as np
import pytest

from smpvisco.core.errors import InputError
from smpvisco.identification.formats import checks as dc

ROWS = np.arange(5, 15)


def test_axis_repeat_is_named_by_its_second_row():
    dc.check_axis("f.csv", np.arange(10.0), ROWS, "time", "s")
    with pytest.raises(InputError, match=r"f.csv:row 9: time 3 s appears twice \(rows 8 and 9\)"):
        dc.check_axis("f.csv", [0, 1, 2, 3, 3, 5, 6, 7, 8, 9], ROWS, "time", "s")


@pytest.mark.parametrize(
    "k, value, problem",
    [(3, -1.0, "non-positive modulus"), (3, 2e7, "out of range"), (3, 0.0, "non-positive")],
)
def test_modulus_out_of_range(k, value, problem):
    E = np.geomspace(100.0, 1.0, 10)
    dc.check_modulus("f.csv", E, ROWS, "E")
    E[k] = value
    with pytest.raises(InputError, match=f"row {ROWS[k]}: .*{problem}"):
        dc.check_modulus("f.csv", E, ROWS, "E")


def test_a_unit_change_inside_the_file_is_a_jump():
    E = np.geomspace(100.0, 1.0, 10)
    E[6:] *= 1e6  # the second part in Pa under an MPa header
    with pytest.raises(InputError, match=r"row 11: .*jumps by a factor 5.99e\+05"):
        dc.check_modulus("f.csv", E / 1e3, ROWS, "E")  # / 1e3: the values stay in range
    # three decades over one interval is the limit: a steep but smooth transition passes
    dc.check_modulus("f.csv", np.geomspace(1e3, 1.0, 10), ROWS, "E")


def test_isotherms_same_temperature_and_no_overlap():
    iso = [
        dc.Isotherm(f"s{k}.csv", str(k), T, lo, hi)
        for k, (T, lo, hi) in enumerate(
            [(190.0, 2.0, 8.0), (184.0, 4.0, 20.0), (178.0, 10.0, 60.0)]
        )
    ]
    assert dc.check_isotherms(iso, 1.0) == []
    scaled = [*iso[:1], dc.Isotherm("s1.csv", "1", 184.0, 0.004, 0.02), iso[2]]
    (err,) = dc.check_isotherms(scaled, 1.0, "sweep")
    assert str(err).startswith("s1.csv: sweep '1' at 184.00 degC") and "neighbours" in str(err)
    # a plateau: ranges 0.05 decades apart are neighbours still; 0.2 decades are not
    flat = [dc.Isotherm("a", "a", 100.0, 88.0, 88.5), dc.Isotherm("b", "b", 92.0, 88.5 * 1.12, 95)]
    assert dc.check_isotherms(flat, 1.0) == []
    (err,) = dc.check_isotherms([flat[0], dc.Isotherm("b", "b", 92.0, 88.5 * 1.6, 150)], 1.0)
    assert str(err).startswith("b: segment 'b'") and "(segment 'a' at 100.00" in str(err)
    same = [*iso[:2], dc.Isotherm("s2.csv", "2", 184.3, 10.0, 60.0)]
    (err,) = dc.check_isotherms(same, 1.0)
    assert "same temperature" in str(err) and str(err).startswith("s1.csv")


def test_setpoint_far_from_the_measured_temperature():
    dc.check_setpoint("f.csv", 184.0, 183.95, 3.0, "metadata 'temperature_setpoint'")
    with pytest.raises(InputError, match="set point 204.000 degC but .* averages 183.950"):
        dc.check_setpoint("f.csv", 204.0, 183.95, 3.0, "metadata 'temperature_setpoint'")


def test_shift_factors_must_decrease_with_temperature():
    T = np.array([170.0, 165.0, 160.0, 155.0])
    dc.check_shift_factors("a.csv", T, [-4.0, -3.5, -3.0, -2.4], ROWS[:4])
    with pytest.raises(
        InputError, match=r"row 7: log10 aT = -9 at 160 degC is out of line .* \(rows 7 and 6\)"
    ):
        dc.check_shift_factors("a.csv", T, [-4.0, -3.5, -9.0, -2.4], ROWS[:4])
    with pytest.raises(InputError, match="appears twice"):
        dc.check_shift_factors("a.csv", [170.0, 170.0], [-4.0, -3.0], ROWS[:2])


def test_collected_errors_give_one_line_per_file():
    errors = [InputError(f"s{k}.csv", "bad", f"row {k}") for k in range(22)]
    with pytest.raises(InputError) as err:
        dc.raise_collected(errors)
    lines = str(err.value).splitlines()
    assert len(lines) == 22 and lines[0].startswith("s0.csv:row 0: bad [1 of 22 problems")
    assert all(line.strip().startswith(f"s{k}.csv:row {k}") for k, line in enumerate(lines))
