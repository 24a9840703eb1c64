"""The FE cards carry the shift law: each is read back by a reader written here from the
target code's documented formula (not from the exporter's code), and its log10 a(T) is
compared with the workflow's own law at 20 temperatures across the data.

Tolerances. Closed forms (WLF, Arrhenius, the polynomial in the UTRS): 1e-9 decades. The
constants are written with 17 significant digits, so the rounding of the card is ~1e-16
relative; what remains is the floating-point evaluation of |log10 a| <= ~20 decades,
~1e-14, and for the Arrhenius route ln -> log10 by one division. 1e-9 leaves five
decades of margin and still fails on any wrong constant, sign, unit (degC vs K, ln vs log10)
or reference temperature, which move log10 a by >= 1e-3 decade over the range. Table
routes: the error the card states (measured by the exporter at four points per interval),
which must reach the refinement target of 1e-9 decades for these laws, and 1.5 times it at
points the exporter did not measure (the error inside an interval is a smooth quartic-like
bump whose maximum four samples catch to within that factor). LS-DYNA's fitted WLF for a
law it cannot hold: the deviation the card states.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest
from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

from smpvisco.identification.card_exports.abaqus import abaqus_card, abaqus_utrs
from smpvisco.identification.card_exports.ansys import ansys_card
from smpvisco.identification.card_exports.context import ExportContext
from smpvisco.identification.card_exports.lsdyna import lsdyna_card
from smpvisco.identification.card_exports.plain import plain_card, shift_table_frame
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.shift.function import ShiftFunction

LN10 = np.log(10.0)
CLOSED_FORM_TOL = 1e-9  # decades; see the module docstring
TABLE_ERROR_CEILING = 1e-9  # decades: the table's refinement target, reached for these laws

PAPER_CUBIC = ShiftFunction.polynomial([2.76e-6, -4.78e-4, -0.171, 28.2])
WLF = ShiftFunction.wlf(8.86, 101.6, 120.0)
ARRHENIUS = ShiftFunction.arrhenius(250e3, 100.0)


class PiecewiseShift:
    """Arrhenius below T_t, WLF above, joined with equal value at T_t (a law of the kind
    another issue adds; only ``log10a`` is offered, so it goes by the table route)."""

    def __init__(self, T_t=110.0, Ea=300e3, C1=12.0, C2=60.0, T_ref=100.0):
        self.T_t, self.wlf = T_t, ShiftFunction.wlf(C1, C2, T_ref)
        self.arr = ShiftFunction.arrhenius(Ea, T_t)
        self.offset = float(self.wlf.log10a(T_t))

    def log10a(self, T):
        T = np.asarray(T, dtype=float)
        below = self.arr.log10a(np.minimum(T, self.T_t)) + self.offset
        return np.where(T < self.T_t, below, self.wlf.log10a(np.maximum(T, self.T_t)))

    def dlog10a_dT(self, T):
        T = np.asarray(T, dtype=float)
        below = self.arr.dlog10a_dT(np.minimum(T, self.T_t))
        return np.where(T < self.T_t, below, self.wlf.dlog10a_dT(np.maximum(T, self.T_t)))


class TabulatedShift:
    """A monotone spline through measured-like factors (a tabulated law)."""

    def __init__(self):
        T = np.array([40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0, 175.0])
        self.spline = PchipInterpolator(T, np.array([14.0, 9.5, 5.2, 1.8, 0.0, -1.4, -2.5, -3.1]))

    def log10a(self, T):
        return self.spline(np.asarray(T, dtype=float))

    def dlog10a_dT(self, T):
        return self.spline.derivative()(np.asarray(T, dtype=float))


LAWS = {
    "paper_cubic": PAPER_CUBIC,
    "wlf": WLF,
    "arrhenius": ARRHENIUS,
    "piecewise": PiecewiseShift(),
    "tabulated": TabulatedShift(),
}


def _series(shift):
    return PronySeries.from_tensile_moduli(
        T_ref=120.0,
        shift=shift,
        tau=np.logspace(6, -4, 11),
        E=np.linspace(5.0, 120.0, 11),
        E_eq=0.9,
        nu_r=0.5,
        nu_g=0.35,
    )


def _context(paper=False):
    return ExportContext(
        T_min=40.0,
        T_max=172.0,
        dataset="unit_test_material",
        card_route="least_squares",
        law_name="test",
        paper=paper,
    )


CHECK_T = np.linspace(40.0, 172.0, 20)
CHECK_INSIDE = np.linspace(41.3, 170.7, 20)  # off the exporter's own check points


def _stated_error(text, pattern):
    return float(re.search(pattern, text).group(1))


# --- Abaqus ---------------------------------------------------------------------------------


def read_abaqus(text):
    """keyword line -> data rows (floats); ``**`` comments skipped; options parsed."""
    blocks, current = {}, None
    for line in text.splitlines():
        if line.startswith("**") or not line.strip():
            continue
        if line.startswith("*"):
            current = line.upper()
            blocks[current] = []
        else:
            blocks[current].append([float(v) for v in line.split(",")])
    return blocks


def abaqus_log10a(blocks, T):
    """log10 A(theta) by the Abaqus *TRS definitions (WLF: theta0, C1, C2; ARRHENIUS: theta0,
    E0, R with ln A = E0/R (1/(theta - theta_Z) - 1/(theta0 - theta_Z)))."""
    if "*TRS, DEFINITION=WLF" in blocks:
        ((theta0, C1, C2),) = blocks["*TRS, DEFINITION=WLF"]
        return -C1 * (T - theta0) / (C2 + T - theta0)
    ((theta0, E0, R),) = blocks["*TRS, DEFINITION=ARRHENIUS"]
    (zero,) = [float(k.split("=")[1]) for k in blocks if k.startswith("*PHYSICAL CONSTANTS")]
    return E0 / R * (1 / (T - zero) - 1 / (theta0 - zero)) / LN10


def test_abaqus_card_moduli_parse_back():
    s = _series(PAPER_CUBIC)
    blocks = read_abaqus(abaqus_card(s, _context(), "NAFION"))
    G0 = s.G_eq + s.G.sum()
    ((c10, d1),) = blocks["*HYPERELASTIC, NEO HOOKE, MODULI=INSTANTANEOUS"]
    assert c10 == pytest.approx(G0 / 2, rel=1e-15) and d1 == pytest.approx(2 / s.kappa, rel=1e-15)
    rows = np.array(blocks["*VISCOELASTIC, TIME=PRONY"])
    assert rows.shape == (11, 3)  # one term per line: g_i, k_i, tau_i
    np.testing.assert_allclose(rows[:, 0], s.G / G0, rtol=1e-15)
    np.testing.assert_array_equal(rows[:, 1], 0.0)
    np.testing.assert_allclose(rows[:, 2], s.tau, rtol=1e-15)
    assert rows[:, 0].sum() == pytest.approx(1 - s.G_eq / G0)  # g_inf = G_eq / G0
    assert "*MATERIAL, NAME=NAFION" in blocks


@pytest.mark.parametrize("name", ["wlf", "arrhenius"])
def test_abaqus_trs_closed_forms_match_the_law(name):
    law = LAWS[name]
    blocks = read_abaqus(abaqus_card(_series(law), _context()))
    assert f"*TRS, DEFINITION={name.upper()}" in blocks
    err = np.abs(abaqus_log10a(blocks, CHECK_T) - law.log10a(CHECK_T))
    assert err.max() < CLOSED_FORM_TOL


@pytest.mark.parametrize("name", ["paper_cubic", "piecewise", "tabulated"])
def test_abaqus_other_laws_go_by_a_user_subroutine(name):
    text = abaqus_card(_series(LAWS[name]), _context())
    blocks = read_abaqus(text)
    assert blocks["*TRS, DEFINITION=USER"] == []
    assert "abaqus_utrs.f" in text


# --- the generated UTRS, compiled -----------------------------------------------------------

DRIVER = """      PROGRAM DRIVE
      IMPLICIT REAL*8(A-H,O-Z)
      DIMENSION SHIFT(2),TIME(2),PREDEF(1),DPRED(1),STATEV(1),COORDS(1)
      CHARACTER*80 CMNAME
   10 READ(*,*,END=20) TEMP, DTEMP
      CALL UTRS(SHIFT,TEMP,DTEMP,TIME,1.0D0,PREDEF,DPRED,STATEV,
     1 CMNAME,COORDS)
      WRITE(*,'(2ES26.17)') SHIFT(1), SHIFT(2)
      GOTO 10
   20 END
"""


@pytest.fixture(scope="module")
def gfortran():
    exe = shutil.which("gfortran")
    if exe is None:
        if os.environ.get("SMPVISCO_REQUIRE_GFORTRAN") == "1":
            pytest.fail("gfortran is required here (SMPVISCO_REQUIRE_GFORTRAN=1) but missing")
        pytest.skip("gfortran not installed")
    return exe


def run_utrs(gfortran, source, tmp_path, temps, dtemp):
    """Compile the UTRS with a driver and return SHIFT(1), SHIFT(2) per temperature."""
    (tmp_path / "ABA_PARAM.INC").write_text("      IMPLICIT REAL*8(A-H,O-Z)\n")
    (tmp_path / "utrs.f").write_text(source)
    (tmp_path / "drive.f").write_text(DRIVER)
    exe = tmp_path / "drive"
    subprocess.run(
        [gfortran, "-ffixed-form", "-O0", "-Wall", "-o", str(exe), "drive.f", "utrs.f"],
        cwd=tmp_path,
        check=True,
        capture_output=True,
    )
    stdin = "\n".join(f"{float(t)!r} {float(dtemp)!r}" for t in temps) + "\n"
    out = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, check=True)
    return np.array([[float(v) for v in line.split()] for line in out.stdout.splitlines()])


@pytest.mark.parametrize("name", list(LAWS))
def test_generated_utrs_reproduces_the_law(gfortran, tmp_path, name):
    law = LAWS[name]
    series, context = _series(law), _context()
    source = abaqus_utrs(series, context)
    assert max(len(line) for line in source.splitlines()) <= 72  # fixed-form columns
    shift = run_utrs(gfortran, source, tmp_path, CHECK_INSIDE, dtemp=0.5)
    start, end = np.log10(shift[:, 0]), np.log10(shift[:, 1])
    if name in ("piecewise", "tabulated"):
        tol = _stated_error(abaqus_card(series, context), r"interpolation error <= (\S+) decades")
        assert tol < TABLE_ERROR_CEILING
        tol *= 1.5  # the stated maximum is over the exporter's points, these are others
    else:
        tol = CLOSED_FORM_TOL
    assert np.abs(end - law.log10a(CHECK_INSIDE)).max() < tol
    assert np.abs(start - law.log10a(CHECK_INSIDE - 0.5)).max() < tol  # SHIFT(1): T - dT


# --- ANSYS ----------------------------------------------------------------------------------


def read_ansys(text):
    """{TB lab: (fields of the TB command, {location: value})}; TOFFST kept."""
    tables, current, offset = {}, None, 0.0
    for line in text.splitlines():
        if line.startswith("!") or not line.strip():
            continue
        fields = line.split(",")
        if fields[0] == "TB":
            current = fields[1]
            tables[current] = (fields, {})
        elif fields[0] == "TOFFST":
            offset = float(fields[1])
        else:
            assert fields[0] == "TBDATA" and len(fields) - 2 <= 6  # at most 6 values a line
            for k, v in enumerate(fields[2:]):
                tables[current][1][int(fields[1]) + k] = float(v)
    return tables, offset


def ansys_log10a(tables, offset, T):
    """log10 a = -log10 A by ANSYS's shift functions (A multiplies time)."""
    fields, data = tables["SHIFT"]
    c = [data[k] for k in sorted(data)]
    if fields[5] == "WLF":
        return -(c[1] * (T - c[0]) / (c[2] + T - c[0]))
    if fields[5] == "TN":
        return -(c[1] * (1 / (c[0] + offset) - 1 / (T + offset))) / LN10
    n = int(c[0])
    nodes = np.array(c[1 : 1 + n])
    spline = CubicHermiteSpline(nodes, c[1 + n : 1 + 2 * n], c[1 + 2 * n : 1 + 3 * n])
    return spline(np.clip(T, nodes[0], nodes[-1]))


def test_ansys_card_moduli_parse_back():
    s = _series(WLF)
    tables, _ = read_ansys(ansys_card(s, _context(), mat_id=3))
    G0 = s.G_eq + s.G.sum()
    fields, hyper = tables["HYPER"]
    assert [hyper[1], hyper[2]] == pytest.approx([G0, 2.0 / s.kappa], rel=1e-15)
    fields, values = tables["PRONY"]
    assert fields[:5] == ["TB", "PRONY", "3", "1", "11"] and fields[5] == "SHEAR"
    assert sorted(values) == list(range(1, 23))  # contiguous locations 1..2N
    flat = np.array([values[k] for k in range(1, 23)])
    np.testing.assert_allclose(flat[0::2], s.G / G0, rtol=1e-15)
    np.testing.assert_allclose(flat[1::2], s.tau, rtol=1e-15)


@pytest.mark.parametrize("name", list(LAWS))
def test_ansys_shift_matches_the_law(name):
    law = LAWS[name]
    text = ansys_card(_series(law), _context())
    tables, offset = read_ansys(text)
    expected = {"wlf": "WLF", "arrhenius": "TN"}.get(name, "USER")
    assert tables["SHIFT"][0][5] == expected
    err = np.abs(ansys_log10a(tables, offset, CHECK_INSIDE) - law.log10a(CHECK_INSIDE)).max()
    if expected == "USER":
        stated = _stated_error(text, r"interpolation error <= (\S+) decades")
        assert stated <= TABLE_ERROR_CEILING and err < 1.5 * stated
    else:
        assert err < CLOSED_FORM_TOL


# --- LS-DYNA --------------------------------------------------------------------------------


def read_lsdyna(text):
    """The data lines of *MAT_GENERAL_VISCOELASTIC (``$`` comments skipped)."""
    rows, inside = [], False
    for line in text.splitlines():
        if line.startswith("$") or not line.strip():
            continue
        if line.startswith("*"):
            inside = line.strip() == "*MAT_GENERAL_VISCOELASTIC"
            continue
        if inside:
            rows.append([float(v) for v in line.split(",")])
    return rows


def lsdyna_log10a(rows, T, kelvin):
    """log10 a = -ln PHI / ln 10 with MAT_076's PHI (WLF, or Arrhenius when B = 0)."""
    TREF, A, B = rows[-1]
    T = T + 273.15 if kelvin else T
    ln_phi = -A * (1 / T - 1 / TREF) if B == 0 else -A * (T - TREF) / (B + T - TREF)
    return -ln_phi / LN10


def test_lsdyna_card_terms_parse_back():
    s = _series(WLF)
    rows = read_lsdyna(lsdyna_card(s, _context()))
    assert rows[0][2] == pytest.approx(s.kappa, rel=1e-15)  # BULK
    terms = np.array(rows[2:-1])
    assert terms.shape == (12, 4)
    assert terms[0, :2].tolist() == pytest.approx([s.G_eq, 0.0])  # equilibrium: BETA = 0
    np.testing.assert_allclose(terms[1:, 0], s.G, rtol=1e-15)
    np.testing.assert_allclose(terms[1:, 1], 1 / s.tau, rtol=1e-15)
    np.testing.assert_array_equal(terms[:, 2:], 0.0)  # no bulk relaxation


@pytest.mark.parametrize("name", list(LAWS))
def test_lsdyna_shift_matches_the_law(name):
    law = LAWS[name]
    text = lsdyna_card(_series(law), _context())
    rows = read_lsdyna(text)
    err = np.abs(
        lsdyna_log10a(rows, CHECK_T, kelvin=name == "arrhenius") - law.log10a(CHECK_T)
    ).max()
    if name in ("wlf", "arrhenius"):
        assert err < CLOSED_FORM_TOL
    else:  # the fitted WLF: within what the card states, and the statement is honest
        stated = _stated_error(text, r"largest deviation (\S+) decades")
        assert err <= stated * (1 + 1e-2)
        assert stated > 0


# --- plain JSON / CSV -----------------------------------------------------------------------


@pytest.mark.parametrize("name", list(LAWS))
def test_plain_card_round_trips(tmp_path, name):
    law = LAWS[name]
    s, context = _series(law), _context()
    path = tmp_path / "card.json"
    path.write_text(json.dumps(plain_card(s, context)))
    card = json.loads(path.read_text())
    assert card["units"]["temperature"] == "degC"
    np.testing.assert_allclose(card["prony"]["tau_s"], s.tau, rtol=1e-15)
    np.testing.assert_allclose(card["prony"]["G_MPa"], s.G, rtol=1e-15)
    table = card["shift"]["table"]
    spline = CubicHermiteSpline(table["T_C"], table["log10_a"], table["dlog10a_dT_per_C"])
    stated = table["max_error_decades"]
    assert stated <= TABLE_ERROR_CEILING
    assert np.abs(spline(CHECK_INSIDE) - law.log10a(CHECK_INSIDE)).max() < 1.5 * stated
    np.testing.assert_allclose(card["check"]["T_C"], CHECK_T)
    assert np.abs(np.array(card["check"]["log10_a"]) - law.log10a(CHECK_T)).max() < 1e-12
    if card["shift"]["law"] is not None:  # the package's own law, read back exactly
        again = ShiftFunction.from_dict(card["shift"]["law"])
        assert np.abs(again.log10a(CHECK_T) - law.log10a(CHECK_T)).max() < CLOSED_FORM_TOL
    csv = tmp_path / "shift_table.csv"
    shift_table_frame(s, context).to_csv(csv, index=False)
    frame = pd.read_csv(csv)
    spline = CubicHermiteSpline(frame["T_C"], frame["log10_a"], frame["dlog10a_dT_per_C"])
    assert np.abs(spline(CHECK_INSIDE) - law.log10a(CHECK_INSIDE)).max() < 1.5 * stated


# --- what the comments say ------------------------------------------------------------------


@pytest.mark.parametrize(
    "card", [abaqus_card, ansys_card, lsdyna_card, lambda s, c: json.dumps(plain_card(s, c))]
)
def test_comments_describe_this_run_and_cite_the_paper_only_on_a_paper_run(card):
    s = _series(PAPER_CUBIC)
    own = card(s, _context(paper=False))
    assert "unit_test_material" in own and "least_squares" in own
    assert "degC" in own and "dt / a(T)" in own
    assert "Xiao" not in own and "paper" not in own.lower()
    assert "Xiao, Guo & Nguyen" in card(s, _context(paper=True))


def test_write_cards_takes_the_range_and_the_law_name_from_the_run(tmp_path):
    from types import SimpleNamespace

    from smpvisco.identification.card_exports.write import context_from_run, write_cards

    factors = tmp_path / "shift_factors.csv"
    pd.DataFrame({"temperature_C": [60.0, 45.0, 150.0], "log10_aT": [1.0, 2.0, -1.0]}).to_csv(
        factors, index=False
    )
    fit = tmp_path / "shift_fit.json"
    fit.write_text(json.dumps({"selected": "wlf"}))
    context = context_from_run(
        factors, fit, dataset="my_specimen", card_route="staircase", paper=False
    )
    assert (context.T_min, context.T_max, context.law_name) == (45.0, 150.0, "wlf")
    names = ("abaqus", "abaqus_utrs", "ansys", "lsdyna", "card_json", "shift_table")
    paths = SimpleNamespace(**{n: tmp_path / n for n in names})
    write_cards(_series(WLF), context, paths)
    assert all((tmp_path / n).stat().st_size > 0 for n in names)
    assert "my_specimen" in (tmp_path / "abaqus").read_text()
    assert json.loads((tmp_path / "card_json").read_text())["source"]["law_selected"] == "wlf"
