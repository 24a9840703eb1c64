"""A generated Fortran shift law: function SMPLOG10A(T) and the Abaqus user subroutine UTRS.

Fixed-form Fortran 77 with double precision (what Abaqus/Standard compiles from a ``.f``
file; gfortran compiles it as it is). ``SMPLOG10A(T)`` returns log10 a(T), T in degC, by the
law's closed form (Horner's rule for the polynomial, as ``numpy.polyval``; WLF; Arrhenius
with T + 273.15 K) or, for any other law, by the cubic-Hermite table of
:mod:`smpvisco.identification.card_exports.table`. UTRS returns the shift factors a (not
log10 a) at the start (TEMP - DTEMP, SHIFT(1)) and at the end (TEMP, SHIFT(2)) of the
increment; Abaqus integrates the reduced time dt_r = dt / a from them, the package's
convention.
"""

from __future__ import annotations

import numpy as np

from smpvisco.identification.card_exports.context import (
    GAS_CONSTANT,
    KELVIN_OFFSET,
    law_formula,
    law_kind,
)
from smpvisco.identification.card_exports.table import tabulate


def dnum(x) -> str:
    """A double-precision literal with 17 significant digits."""
    return f"{float(x):.16e}".replace("e", "D")


def _data(name, values) -> list[str]:
    return [f"      DATA {name}({k + 1}) /{dnum(v)}/" for k, v in enumerate(values)]


def _parameters(**values) -> list[str]:
    return [f"      PARAMETER ({name} = {dnum(v)})" for name, v in values.items()]


def _body(law, T_min, T_max) -> tuple[list[str], list[str]]:
    """(declarations + DATA, executable lines) of SMPLOG10A for the law's route."""
    kind = law_kind(law)
    if kind == "polynomial":
        c = np.asarray(law.coefficients, dtype=float)
        decl = ["      INTEGER I", f"      DOUBLE PRECISION C({c.size})", *_data("C", c)]
        run = [
            "      SMPLOG10A = C(1)",
            f"      DO 10 I = 2, {c.size}",
            "        SMPLOG10A = SMPLOG10A*T + C(I)",
            "   10 CONTINUE",
        ]
        return decl, run
    if kind == "wlf":
        decl = [
            "      DOUBLE PRECISION C1, C2, TR",
            *_parameters(C1=law.C1, C2=law.C2, TR=law.T_ref),
        ]
        return decl, ["      SMPLOG10A = -C1*(T - TR)/(C2 + T - TR)"]
    if kind == "arrhenius":
        slope = law.Ea / (GAS_CONSTANT * np.log(10.0))
        decl = [
            "      DOUBLE PRECISION B, TRK, T0",
            *_parameters(B=slope, T0=KELVIN_OFFSET, TRK=law.T_ref + KELVIN_OFFSET),
        ]
        return decl, ["      SMPLOG10A = B*(1.0D0/(T + T0) - 1.0D0/TRK)"]
    table, _ = tabulate(law, T_min, T_max)
    n = table.T.size
    decl = [
        "      INTEGER K, LO, HI",
        "      DOUBLE PRECISION TC, H, S, H00, H10, H01, H11",
        f"      DOUBLE PRECISION TN({n}), VN({n}), DN({n})",
        *_data("TN", table.T),
        *_data("VN", table.value),
        *_data("DN", table.slope),
    ]
    run = [
        "C     outside the table its end value is held",
        f"      TC = MIN(MAX(T, TN(1)), TN({n}))",
        "C     bisection for the interval TN(K) <= TC < TN(K+1)",
        "      LO = 1",
        f"      HI = {n}",
        "   10 IF (HI - LO .GT. 1) THEN",
        "        K = (LO + HI)/2",
        "        IF (TC .GE. TN(K)) THEN",
        "          LO = K",
        "        ELSE",
        "          HI = K",
        "        END IF",
        "        GOTO 10",
        "      END IF",
        "      K = LO",
        "      H = TN(K+1) - TN(K)",
        "      S = (TC - TN(K))/H",
        "      H00 = (1.0D0 + 2.0D0*S)*(1.0D0 - S)**2",
        "      H10 = S*(1.0D0 - S)**2",
        "      H01 = S**2*(3.0D0 - 2.0D0*S)",
        "      H11 = S**2*(S - 1.0D0)",
        "      SMPLOG10A = H00*VN(K) + H10*H*DN(K) + H01*VN(K+1)",
        "     1  + H11*H*DN(K+1)",
    ]
    return decl, run


def _wrap_comment(text: str, width: int = 66) -> list[str]:
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return [f"C     {chunk}" for chunk in [*lines, line]]


def utrs_source(law, T_min: float, T_max: float, header: list[str] = ()) -> str:
    """Fixed-form Fortran: ``SMPLOG10A(T)`` for ``law`` and the Abaqus ``UTRS`` calling it.

    ``T_min``/``T_max`` (degC): the data's range, which sets the table of a law without a
    closed form; ``header``: comment lines (without the comment character).
    """
    decl, run = _body(law, T_min, T_max)
    lines = [c for text in header or [law_formula(law)] for c in _wrap_comment(text)]
    lines += [
        "C",
        "      DOUBLE PRECISION FUNCTION SMPLOG10A(T)",
        "C     log10 of the shift factor a(T), T in degC",
        "      IMPLICIT NONE",
        "      DOUBLE PRECISION T",
        *decl,
        *run,
        "      RETURN",
        "      END",
        "C",
        "C     Abaqus/Standard: *TRS, DEFINITION=USER calls UTRS per point",
        "C     and increment",
        "      SUBROUTINE UTRS(SHIFT,TEMP,DTEMP,TIME,DTIME,PREDEF,DPRED,",
        "     1 STATEV,CMNAME,COORDS)",
        "      INCLUDE 'ABA_PARAM.INC'",
        "      CHARACTER*80 CMNAME",
        "      DIMENSION SHIFT(2),TIME(2),PREDEF(1),DPRED(1),STATEV(1),",
        "     1 COORDS(1)",
        "      DOUBLE PRECISION SMPLOG10A",
        "      SHIFT(1) = 10.0D0**SMPLOG10A(TEMP - DTEMP)",
        "      SHIFT(2) = 10.0D0**SMPLOG10A(TEMP)",
        "      RETURN",
        "      END",
    ]
    too_long = [line for line in lines if len(line) > 72]
    if too_long:  # a fixed-form compiler ignores columns 73+: never emit such a line
        raise ValueError(f"Fortran line over 72 columns: {too_long[0]!r}")
    return "\n".join(lines) + "\n"
