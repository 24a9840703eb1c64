"""Instrument-style exports of frequency sweeps, written by small generator functions.

The tests build every layout from the same sweeps (the shipped virtual sweeps), so that a
reader that understands the layout must give the same sweeps as the project's own CSV.
Values are written with ``repr`` (shortest round-trip form): a layout changes only how the
numbers are framed, never the numbers.

The layouts follow what instrument software writes (docs/instrument-exports.md):

* ``netzsch_text``: whitespace-aligned columns; line 1 names (``Index Ts t f F x Phase E'
  E" E* tan_delta Tr``), line 2 units in brackets (``[#] [°C] [s] [Hz] ...``), data, then a
  trailer line such as ``]11[SAMPLE-ID_Freq0.1-100_``; ``Ts`` the measured temperature,
  ``Tr`` the set point; latin-1 by default, so that the degree sign is the byte 0xB0.
* ``units_row_csv``: pyvisco's user layout, a names row and a units row under it.
* variants of either: another encoding (cp1252, UTF-16 with its BOM, UTF-8 with a BOM), tab
  or comma separation, CR-only or CRLF line ends, quoted fields, comment lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

NETZSCH_NAMES = ("Index", "Ts", "t", "f", "F", "x", "Phase", "E'", 'E"', "E*", "tan_delta", "Tr")
NETZSCH_UNITS = ("#", "°C", "s", "Hz", "N", "µm", "°", "MPa", "MPa", "MPa", "-", "°C")


@dataclass(frozen=True)
class Sweep:
    """One isothermal sweep: set point (degC), frequency (Hz), measured T (degC), E', E''."""

    setpoint: float
    frequency_Hz: np.ndarray
    temperature_C: np.ndarray
    storage_MPa: np.ndarray
    loss_MPa: np.ndarray


def read_project_sweep(path: Path) -> Sweep:
    """A sweep of the project's own CSV layout, read without the package (an independent
    route: the tests compare the package's reading of a layout with this)."""
    lines = Path(path).read_text().splitlines()
    setpoint = next(
        float(s.split(":", 1)[1]) for s in lines if s.startswith("# temperature_setpoint")
    )
    body = [s.split(",") for s in lines if s and not s.startswith("#")][1:]
    f, T, E1, E2 = (np.array([float(r[k]) for r in body]) for k in range(4))
    return Sweep(setpoint, f, T, E1, E2)


def _netzsch_rows(sweep: Sweep, start_index: int = 1):
    """Rows of the Netzsch columns for one sweep (numbers as text)."""
    rows = []
    t = 0.0
    for k, (f, T, e1, e2) in enumerate(
        zip(sweep.frequency_Hz, sweep.temperature_C, sweep.storage_MPa, sweep.loss_MPa, strict=True)
    ):
        t += 5.0 / f + 10.0  # a few cycles per frequency: plausible, never read as data
        tan = e2 / e1
        cells = (
            str(start_index + k),
            repr(float(T)),
            f"{t:.2f}",
            repr(float(f)),
            "1.523",
            "12.50",
            f"{math.degrees(math.atan(tan)):.4f}",
            repr(float(e1)),
            repr(float(e2)),
            repr(float(math.hypot(e1, e2))),
            repr(float(tan)),
            repr(float(sweep.setpoint)),
        )
        rows.append(cells)
    return rows


def _align(rows, sep: str) -> list[str]:
    if sep != "aligned":
        return [sep.join(r) for r in rows]
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    return ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]


def netzsch_text(
    sweeps,
    *,
    encoding="latin-1",
    sep="aligned",
    newline="\n",
    trailer=True,
    comments=(),
    quote=False,
    units=NETZSCH_UNITS,
    names=NETZSCH_NAMES,
) -> bytes:
    """The bytes of a Netzsch-style text export of one or more sweeps (one table)."""
    header = [tuple(names), tuple(f"[{u}]" for u in units)]
    body = []
    for sweep in sweeps:
        body += _netzsch_rows(sweep, start_index=len(body) + 1)
    if quote:  # as a spreadsheet quotes: the field in quotes, a quote inside doubled

        def q(c):
            return '"' + c.replace('"', '""') + '"'

        header = [tuple(q(c) for c in r) for r in header]
        body = [tuple(q(c) for c in r) for r in body]
    lines = [*comments, *_align(header + body, sep)]
    if trailer:
        lines.append("]11[SAMPLE-ID_Freq0.1-100_")
    return (newline.join(lines) + newline).encode(encoding)


def units_row_csv(
    sweeps,
    *,
    encoding="utf-8-sig",
    sep=",",
    unit_space=" ",
    temperature_unit="C",
    newline="\n",
    with_set_column=True,
) -> bytes:
    """pyvisco's user layout: ``f,E_stor,E_loss,T,Set`` over ``Hz, MPa, MPa, C, -``."""
    names = ["f", "E_stor", "E_loss", "T"] + (["Set"] if with_set_column else [])
    units = ["Hz", "MPa", "MPa", temperature_unit] + (["-"] if with_set_column else [])
    lines = [sep.join(names), (sep + unit_space).join(units)]
    for k, s in enumerate(sweeps):
        for f, T, e1, e2 in zip(
            s.frequency_Hz, s.temperature_C, s.storage_MPa, s.loss_MPa, strict=True
        ):
            cells = [repr(float(f)), repr(float(e1)), repr(float(e2)), repr(float(T))]
            lines.append(sep.join(cells + ([str(k)] if with_set_column else [])))
    return (newline.join(lines) + newline).encode(encoding)


def write_per_temperature(folder: Path, sweeps, writer, suffix=".txt", **options) -> list[Path]:
    """One file per sweep, named after its set point (the order the instrument writes)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, s in enumerate(sweeps):
        path = folder / f"sweep_{k + 1:02d}_{s.setpoint:g}C{suffix}"
        path.write_bytes(writer([s], **options))
        paths.append(path)
    return paths


def units_row_xlsx(path: Path, sweeps, title_rows=("Exported Data",)) -> Path:
    """A spreadsheet as Eplexor exports one: title rows, names, a units row (blank for tan
    delta), then all sweeps in one sheet."""
    import pandas as pd

    names = ["Nr", "f", "T", "E'", "E''", "tan delta"]
    units = [None, "Hz", "°C", "MPa", "MPa", None]
    rows, k = [], 0
    for s in sweeps:
        for f, T, e1, e2 in zip(
            s.frequency_Hz, s.temperature_C, s.storage_MPa, s.loss_MPa, strict=True
        ):
            k += 1
            rows.append([k, float(f), float(T), float(e1), float(e2), float(e2 / e1)])
    block = [[t] + [None] * 5 for t in title_rows] + [names, units] + rows
    pd.DataFrame(block).to_excel(path, header=False, index=False, sheet_name="Exported Data")
    return path
