"""The bad and legitimate cases of the table formats, the instrument layouts and the
config file (the corpus that tests/test_corpus_formats.py runs and tests/test_reliability.py
samples end to end), and the clean base dataset each case starts from."""

from __future__ import annotations

import copy
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from helpers import corpus as seg_corpus
from helpers import instrument_fixtures as fx
from helpers.corpus import Case, cell, chain, edit, meta, remove, set_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
SWEEPS = REPO / "data/raw/virtual_nafion_sweeps"
SWEEP_FILES = ("sweep_01_190C.csv", "sweep_02_184C.csv", "sweep_03_178C.csv", "sweep_04_172C.csv")
MASTER = REPO / "data/raw/virtual_wlf_master"

FREQ = Path("sweeps") / "sweep_02_184C.csv"
FREQ_HEADER_LINE = 7  # editor line of the header in the shipped sweep files
FREQ_HEADER = (
    "frequency [Hz],temperature [degC],storage_modulus [MPa],loss_modulus [MPa],tan_delta [-]"
)
FREQ_ROW = 15  # a data row (lines 8..23)
MASTER_FILE = Path("master.csv")
MASTER_HEADER_LINE = 4
MASTER_HEADER = "Time (min),E(t) (Pa)"
MASTER_ROW = 100
SHIFT_FILE = Path("shift.csv")
SHIFT_HEADER_LINE = 4
SHIFT_HEADER = "temperature [degC],log10_aT,log10_aT_std"
SHIFT_ROW = 10


def header_at(line, text):
    def fn(lines):
        lines[line - 1] = text

    return fn


def use(kind):
    """The config of the base of a kind (frequency or master)."""

    def mutate(work, config):
        if kind == "frequency":
            config["dataset"].update(format="frequency", path=str(work / "sweeps"), pattern="*.csv")
            config["mastercurve"]["T_ref"] = 184.0
        else:
            config["dataset"].update(
                format="master_curve",
                path=str(work / MASTER_FILE),
                shift_factors=str(work / SHIFT_FILE),
            )
            config["mastercurve"]["T_ref"] = 117.5

    return mutate


def on(kind, *mutations):
    return chain(use(kind), *mutations)


def scale_cells(line_range, columns, factor):
    def fn(lines):
        for k in line_range:
            cells = lines[k - 1].split(",")
            for c in columns:
                cells[c] = repr(float(cells[c]) * factor)
            lines[k - 1] = ",".join(cells)

    return fn


def write_bytes(rel, data: bytes):
    def mutate(work, config):
        (work / rel).write_bytes(data)

    return mutate


def replace_bytes(rel, old: bytes, new: bytes):
    def mutate(work, config):
        path = work / rel
        path.write_bytes(path.read_bytes().replace(old, new))

    return mutate


# --------------------------------------------------------------------------- generic defects
# The same defect in every table format, expected with the same words as the segment reader.


def _generic(kind, rel, header_line, header, row, axis, value_column, unit_column):
    """Bad cases of one table file: (name, mutation, where, problem)."""
    first_data = header_line + 1
    names = [c.split("[")[0].split("(")[0].strip() for c in header.split(",")]
    n = len(names)
    label = {"frequency": "freq", "master": "master", "shift": "shift"}[kind]
    fmt = "frequency" if kind == "frequency" else "master"
    return [
        Case(
            f"{label}: text cell",
            fmt,
            on(fmt, edit(rel, cell(row, value_column, "abc"))),
            f"row {row}",
            "non-numeric",
        ),
        Case(
            f"{label}: empty cell",
            fmt,
            on(fmt, edit(rel, cell(row, value_column, ""))),
            f"row {row}",
            "missing value",
        ),
        Case(
            f"{label}: nan cell",
            fmt,
            on(fmt, edit(rel, cell(row, value_column, "nan"))),
            f"row {row}",
            "missing value",
        ),
        Case(
            f"{label}: inf cell",
            fmt,
            on(fmt, edit(rel, cell(row, value_column, "inf"))),
            f"row {row}",
            "missing value|not finite",
        ),
        Case(
            f"{label}: 5M-character cell",
            fmt,
            on(fmt, edit(rel, cell(row, value_column, "9" * 5 + "x" * 5_000_000))),
            f"row {row}",
            r"\(5000005 characters\)",
        ),
        Case(
            f"{label}: short row",
            fmt,
            on(fmt, edit(rel, lambda ls: ls.__setitem__(row - 1, "1,2" if n > 2 else "1"))),
            f"row {row}",
            "fields where the header has",
        ),
        Case(
            f"{label}: long row",
            fmt,
            on(fmt, edit(rel, lambda ls: ls.__setitem__(row - 1, ls[row - 1] + ",1"))),
            f"row {row}",
            f"{n + 1} fields",
        ),
        Case(
            f"{label}: header only",
            fmt,
            on(fmt, edit(rel, lambda ls: ls.__delitem__(slice(first_data - 1, None)))),
            f"row {header_line}",
            "no data rows",
        ),
        Case(f"{label}: empty file", fmt, on(fmt, write_bytes(rel, b"")), "", "empty file"),
        Case(
            f"{label}: unknown unit",
            fmt,
            on(
                fmt,
                edit(
                    rel,
                    header_at(
                        header_line,
                        header.replace(
                            header.split(",")[unit_column], f"{names[unit_column]} [furlong]"
                        ),
                    ),
                ),
            ),
            f"column '{names[unit_column].lower()}'",
            "unknown unit 'furlong'",
        ),
        Case(
            f"{label}: duplicate column",
            fmt,
            on(
                fmt,
                edit(
                    rel,
                    lambda ls: (
                        header_at(header_line, header + "," + header.split(",")[axis])(ls),
                        [
                            ls.__setitem__(k, ls[k] + "," + ls[k].split(",")[axis])
                            for k in range(first_data - 1, len(ls))
                        ],
                    ),
                ),
            ),
            f"column '{names[axis].lower()}'",
            "duplicate column",
        ),
        Case(
            f"{label}: repeated axis value",
            fmt,
            on(fmt, edit(rel, lambda ls: cell(row, axis, ls[row - 2].split(",")[axis])(ls))),
            f"row {row}",
            "appears twice",
        ),
        Case(
            f"{label}: not UTF-8, latin-1 or UTF-16 text",
            fmt,
            on(fmt, write_bytes(rel, b"\x00\x01\x02\x03binary\x00\x9d")),
            "",
            "not a text table",
        ),
    ]


def _sweep_temperatures(shift):
    """Every measured temperature of a sweep moved by ``shift`` degC."""

    def fn(lines):
        for k in range(FREQ_HEADER_LINE, len(lines)):
            cells = lines[k].split(",")
            cells[1] = f"{float(cells[1]) + shift:.3f}"
            lines[k] = ",".join(cells)

    return fn


FREQ_BAD = [
    *_generic("frequency", FREQ, FREQ_HEADER_LINE, FREQ_HEADER, FREQ_ROW, 0, 2, 2),
    Case(
        "freq: millipascal",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                header_at(
                    FREQ_HEADER_LINE,
                    FREQ_HEADER.replace("storage_modulus [MPa]", "storage_modulus [mPa]"),
                ),
            ),
        ),
        "column 'storage_modulus'",
        "ambiguous unit 'mPa'",
    ),
    Case(
        "freq: lower-case mpa",
        "frequency",
        on(
            "frequency",
            edit(FREQ, header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("[MPa]", "[mpa]"))),
        ),
        "column 'storage_modulus'",
        "ambiguous unit 'mpa'",
    ),
    Case(
        "freq: sweep scaled x1e-3 overlaps no neighbour",
        "frequency",
        on("frequency", edit(FREQ, scale_cells(range(8, 24), (2, 3), 1e-3))),
        str(FREQ.name),
        "overlap",
    ),
    Case(
        "freq: two sweeps at the same temperature",
        "frequency",
        on(
            "frequency",
            edit(
                Path("sweeps") / "sweep_03_178C.csv",
                lambda ls: (
                    _sweep_temperatures(6.0)(ls),
                    meta("# temperature_setpoint", "# temperature_setpoint [degC]: 184")(ls),
                ),
            ),
        ),
        "sweep_0",
        "same temperature",
    ),
    Case(
        "freq: measured temperature 20 degC from the set point",
        "frequency",
        on(
            "frequency",
            edit(FREQ, meta("# temperature_setpoint", "# temperature_setpoint [degC]: 204")),
        ),
        "metadata 'temperature_setpoint'",
        "set point 204",
    ),
    Case(
        "freq: negative storage",
        "frequency",
        on("frequency", edit(FREQ, cell(FREQ_ROW, 2, "-5"))),
        f"row {FREQ_ROW}",
        "non-positive|must be positive",
    ),
    Case(
        "freq: negative loss",
        "frequency",
        on("frequency", edit(FREQ, cell(FREQ_ROW, 3, "-0.1"))),
        f"row {FREQ_ROW}",
        "non-positive|must be positive",
    ),
    Case(
        "freq: zero frequency",
        "frequency",
        on("frequency", edit(FREQ, cell(8, 0, "0"))),
        "row 8",
        "positive",
    ),
    Case(
        "freq: no modulus column",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                lambda ls: header_at(FREQ_HEADER_LINE, "frequency [Hz],temperature [degC],x,y,z")(
                    ls
                ),
            ),
        ),
        str(FREQ.name),
        "no modulus column",
    ),
    Case(
        "freq: no frequency column",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("frequency [Hz]", "rate [Hz]")),
            ),
        ),
        str(FREQ.name),
        "frequency",
    ),
    Case(
        "freq: not isothermal",
        "frequency",
        on("frequency", edit(FREQ, cell(FREQ_ROW, 1, "189.5"))),
        "column 'temperature'",
        "not isothermal",
    ),
    Case(
        "freq: three frequencies",
        "frequency",
        on("frequency", edit(FREQ, lambda ls: ls.__delitem__(slice(10, None)))),
        str(FREQ.name),
        "at least 4|>= 4",
    ),
    Case(
        "freq: only one sweep",
        "frequency",
        on("frequency", *(remove(Path("sweeps") / n) for n in SWEEP_FILES[1:])),
        "",
        "only one",
    ),
    Case(
        "freq: ms time column only",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("frequency [Hz]", "time [ms]")),
            ),
        ),
        str(FREQ.name),
        "relaxation data",
    ),
    Case(
        "freq: storage 1e308",
        "frequency",
        on("frequency", edit(FREQ, cell(FREQ_ROW, 2, "1e308"))),
        f"row {FREQ_ROW}",
        "not finite|out of range",
    ),
]

MASTER_BAD = [
    *_generic("master", MASTER_FILE, MASTER_HEADER_LINE, MASTER_HEADER, MASTER_ROW, 0, 1, 1),
    Case(
        "master: millipascal",
        "master",
        on("master", edit(MASTER_FILE, header_at(MASTER_HEADER_LINE, "Time (min),E(t) (mPa)"))),
        "column 'e(t)'",
        "ambiguous unit 'mPa'",
    ),
    Case(
        "master: duplicated time",
        "master",
        on(
            "master",
            edit(MASTER_FILE, lambda ls: ls.__setitem__(MASTER_ROW - 1, ls[MASTER_ROW - 2])),
        ),
        f"row {MASTER_ROW}",
        "appears twice",
    ),
    Case(
        "master: negative modulus",
        "master",
        on("master", edit(MASTER_FILE, cell(MASTER_ROW, 1, "-3"))),
        f"row {MASTER_ROW}",
        "non-positive|must be positive",
    ),
    Case(
        "master: missing modulus column",
        "master",
        on("master", edit(MASTER_FILE, header_at(MASTER_HEADER_LINE, "Time (min),x"))),
        str(MASTER_FILE),
        "modulus",
    ),
    Case(
        "master: time and frequency columns",
        "master",
        on("master", edit(MASTER_FILE, header_at(MASTER_HEADER_LINE, "Time (min),f (Hz)"))),
        str(MASTER_FILE),
        "exactly one",
    ),
    Case(
        "master: modulus 1e308 Pa",
        "master",
        on("master", edit(MASTER_FILE, cell(MASTER_ROW, 1, "1e308"))),
        f"row {MASTER_ROW}",
        "not finite|out of range",
    ),
    *[
        Case(c.name.replace("master:", "shift:"), "master", c.mutate, c.where, c.problem)
        for c in _generic("shift", SHIFT_FILE, SHIFT_HEADER_LINE, SHIFT_HEADER, SHIFT_ROW, 0, 1, 0)
        if not c.name.endswith(("5M-character cell", "not UTF-8, latin-1 or UTF-16 text"))
    ],
    Case(
        "shift: factors with a jump (not decreasing with T)",
        "master",
        on("master", edit(SHIFT_FILE, cell(SHIFT_ROW, 1, "-9"))),
        f"row {SHIFT_ROW}",
        "decreas",
    ),
    Case(
        "shift: no log10_aT column",
        "master",
        on("master", edit(SHIFT_FILE, header_at(SHIFT_HEADER_LINE, "temperature [degC],x,y"))),
        str(SHIFT_FILE),
        "log10_aT",
    ),
    Case(
        "shift: one factor",
        "master",
        on(
            "master",
            edit(SHIFT_FILE, lambda ls: ls.__delitem__(slice(SHIFT_HEADER_LINE + 1, None))),
        ),
        str(SHIFT_FILE),
        "at least two",
    ),
]


def _bad_config_text(text):
    def mutate(work, config):
        (work / "run.yaml").write_text(text)

    return mutate


CONFIG_BAD = [
    Case(
        "config: missing shift_factors file",
        "config",
        on("master", set_config("dataset.shift_factors", "nowhere.csv")),
        "dataset.shift_factors",
        "no such file",
    ),
    Case(
        "config: temperature_sweep is a folder",
        "config",
        lambda w, c: c["dataset"].update(temperature_sweep=str(w)),
        "dataset.temperature_sweep",
        "is a folder",
    ),
    Case(
        "config: shift_factors is a folder",
        "config",
        on("master", lambda w, c: c["dataset"].update(shift_factors=str(w))),
        "dataset.shift_factors",
        "is a folder",
    ),
    Case(
        "config: master curve path is a folder",
        "config",
        on("master", lambda w, c: c["dataset"].update(path=str(w))),
        "dataset.path",
        "needs one",
    ),
    Case(
        "config: frequency folder matches nothing",
        "config",
        on("frequency", set_config("dataset.pattern", "*.dat")),
        "dataset.pattern",
        "no files matching",
    ),
    Case(
        "config: script in report.configuration",
        "config",
        set_config("report.configuration", "</script><img src=x onerror=alert(1)>"),
        "configuration",
        "does not match",
    ),
    Case(
        "config: markup in a column name",
        "config",
        set_config("dataset.columns", {"time": "<img src=x onerror=alert(1)>"}),
        "columns",
        "does not match",
    ),
    Case(
        "config: markup in the data path",
        "config",
        set_config("dataset.path", "data/<script>"),
        "dataset.path",
        "does not match",
    ),
    Case(
        "config: header_rows zero",
        "config",
        set_config("dataset.header_rows", 0),
        "header_rows",
        "less than the minimum",
    ),
    Case(
        "config: unknown temperature choice",
        "config",
        set_config("dataset.temperature_column", "oven"),
        "temperature_column",
        "is not one of",
    ),
]

CONFIG_FILE_BAD = [
    Case(
        "config file: YAML syntax error",
        "config_file",
        _bad_config_text("dataset:\n  name: x\n  format segments\n  path: [\n"),
        "line 4",
        "not valid YAML",
    ),
    Case(
        "config file: tab indentation",
        "config_file",
        _bad_config_text("dataset:\n\tname: x\n"),
        "line 2",
        "not valid YAML",
    ),
    Case(
        "config file: a list, not a mapping",
        "config_file",
        _bad_config_text("- dataset\n- mastercurve\n"),
        "",
        "must be a mapping",
    ),
    Case(
        "config file: a bare string",
        "config_file",
        _bad_config_text("just text\n"),
        "",
        "must be a mapping",
    ),
    Case("config file: empty", "config_file", _bad_config_text(""), "", "is empty"),
]

# --------------------------------------------------------------------------- legitimate


def layout(writer, suffix=".txt", pattern=None, grouped=False, config=None, **options):
    """Replace the four base sweeps by instrument files of one layout."""

    def mutate(work, cfg):
        use("frequency")(work, cfg)
        folder = work / "sweeps"
        sweeps = [fx.read_project_sweep(folder / n) for n in SWEEP_FILES]
        for n in SWEEP_FILES:
            (folder / n).unlink()
        if grouped:
            (folder / f"all{suffix}").write_bytes(writer(sweeps, **options))
        else:
            fx.write_per_temperature(folder, sweeps, writer, suffix=suffix, **options)
        cfg["dataset"]["pattern"] = pattern or f"*{suffix}"
        for key, value in (config or {}).items():
            set_config(key, value)(work, cfg)

    return mutate


NZ = fx.netzsch_text
UR = fx.units_row_csv
FREQ_GOOD = [
    Case("netzsch text, latin-1, aligned, one file per temperature", "frequency", layout(NZ)),
    Case("netzsch text, cp1252", "frequency", layout(NZ, encoding="cp1252")),
    Case("netzsch text, UTF-16 with BOM", "frequency", layout(NZ, encoding="utf-16")),
    Case("netzsch text, UTF-8 with BOM", "frequency", layout(NZ, encoding="utf-8-sig")),
    Case("netzsch text, tab-separated", "frequency", layout(NZ, sep="\t")),
    Case("netzsch text, CR-only line ends", "frequency", layout(NZ, newline="\r")),
    Case("netzsch text, CRLF line ends", "frequency", layout(NZ, newline="\r\n")),
    Case("netzsch text, quoted fields", "frequency", layout(NZ, sep="\t", quote=True)),
    Case(
        "netzsch text, comment lines above",
        "frequency",
        layout(NZ, comments=("# instrument: Eplexor", "# operator: anna")),
    ),
    Case("netzsch text, no trailer", "frequency", layout(NZ, trailer=False)),
    Case("netzsch text, one table grouped by set point", "frequency", layout(NZ, grouped=True)),
    Case(
        "netzsch text, header_rows given",
        "frequency",
        layout(NZ, config={"dataset.header_rows": 2}),
    ),
    Case(
        "netzsch text, degree sign spelled deg C",
        "frequency",
        layout(NZ, units=tuple("deg C" if u == "°C" else u for u in fx.NETZSCH_UNITS)),
    ),
    Case(
        "netzsch text, degree sign spelled ºC (ordinal indicator)",
        "frequency",
        layout(
            NZ, encoding="utf-8", units=tuple("ºC" if u == "°C" else u for u in fx.NETZSCH_UNITS)
        ),
    ),
    Case(
        "netzsch text, measured column chosen in config",
        "frequency",
        layout(NZ, config={"dataset.temperature_column": "measured"}),
    ),
    Case(
        "units row CSV, one table grouped by Set (pyvisco layout)",
        "frequency",
        layout(UR, suffix=".csv", grouped=True),
    ),
    Case(
        "units row CSV, one file per temperature",
        "frequency",
        layout(UR, suffix=".csv", with_set_column=False),
    ),
    Case(
        "units row CSV, degC spelled °C",
        "frequency",
        layout(UR, suffix=".csv", grouped=True, temperature_unit="°C"),
    ),
    Case(
        "units row CSV, tab-separated",
        "frequency",
        layout(UR, suffix=".tsv", grouped=True, sep="\t"),
    ),
    Case(
        "units row CSV, latin-1",
        "frequency",
        layout(UR, suffix=".csv", grouped=True, encoding="latin-1", temperature_unit="°C"),
    ),
    Case(
        "freq CSV, quoted fields",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                lambda ls: [
                    ls.__setitem__(k, ",".join(f'"{c}"' for c in ls[k].split(",")))
                    for k in range(FREQ_HEADER_LINE - 1, len(ls))
                ],
            ),
        ),
    ),
    Case(
        "freq CSV, comment and blank lines among the data",
        "frequency",
        on(
            "frequency",
            edit(FREQ, lambda ls: ls.insert(FREQ_ROW, "# door opened") or ls.insert(FREQ_ROW, "")),
        ),
    ),
    Case(
        "freq CSV, CR-only line ends",
        "frequency",
        on("frequency", replace_bytes(FREQ, b"\n", b"\r")),
    ),
    Case(
        "freq CSV, CRLF line ends",
        "frequency",
        on("frequency", replace_bytes(FREQ, b"\n", b"\r\n")),
    ),
    Case(
        "freq CSV, UTF-8 byte order mark",
        "frequency",
        on(
            "frequency",
            lambda w, c: (w / FREQ).write_bytes(b"\xef\xbb\xbf" + (w / FREQ).read_bytes()),
        ),
    ),
    Case(
        "freq CSV, units in parentheses",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ, header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("[", "(").replace("]", ")"))
            ),
        ),
    ),
    Case(
        "freq CSV, storage and loss in Pa",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                lambda ls: (
                    scale_cells(range(8, 24), (2, 3), 1e6)(ls),
                    header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("[MPa]", "[Pa]"))(ls),
                ),
            ),
        ),
    ),
    Case(
        "freq CSV, frequency in rad/s",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                lambda ls: (
                    scale_cells(range(8, 24), (0,), 2 * np.pi)(ls),
                    header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("[Hz]", "[rad/s]"))(ls),
                ),
            ),
        ),
    ),
    Case(
        "freq CSV, temperature in K",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                lambda ls: (
                    [
                        ls.__setitem__(
                            k,
                            ",".join(
                                [
                                    c if j != 1 else repr(float(c) + 273.15)
                                    for j, c in enumerate(ls[k].split(","))
                                ]
                            ),
                        )
                        for k in range(7, 23)
                    ],
                    meta("# temperature_setpoint", "# temperature_setpoint [K]: 457.15")(ls),
                    header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("[degC]", "[K]"))(ls),
                ),
            ),
        ),
    ),
    Case(
        "freq CSV, temperature spelled °C",
        "frequency",
        on("frequency", edit(FREQ, header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("degC", "°C")))),
    ),
    Case(
        "freq CSV, temperature spelled deg. C",
        "frequency",
        on(
            "frequency",
            edit(FREQ, header_at(FREQ_HEADER_LINE, FREQ_HEADER.replace("degC", "deg. C"))),
        ),
    ),
    Case(
        "freq CSV, extra columns",
        "frequency",
        on(
            "frequency",
            edit(
                FREQ,
                lambda ls: [
                    ls.__setitem__(
                        k, ls[k] + (",force [N],note" if k == FREQ_HEADER_LINE - 1 else ",1.5,x")
                    )
                    for k in range(FREQ_HEADER_LINE - 1, len(ls))
                ],
            ),
        ),
    ),
    Case(
        "freq CSV, rows shuffled",
        "frequency",
        on("frequency", edit(FREQ, lambda ls: ls.__setitem__(slice(7, None), ls[7:][::-1]))),
    ),
]


def xlsx_layout(work, cfg):
    use("frequency")(work, cfg)
    folder = work / "sweeps"
    sweeps = [fx.read_project_sweep(folder / n) for n in SWEEP_FILES]
    for n in SWEEP_FILES:
        (folder / n).unlink()
    fx.units_row_xlsx(folder / "export.xlsx", sweeps)
    cfg["dataset"]["pattern"] = "*.xlsx"


FREQ_GOOD.append(
    Case("spreadsheet, title row, names, units row (Eplexor layout)", "frequency", xlsx_layout)
)

MASTER_GOOD = [
    Case(
        "master, units row under the names",
        "master",
        on(
            "master",
            edit(
                MASTER_FILE,
                lambda ls: (
                    header_at(MASTER_HEADER_LINE, "Time,E(t)")(ls),
                    ls.insert(MASTER_HEADER_LINE, "min,Pa"),
                ),
            ),
        ),
    ),
    Case(
        "master, quoted fields",
        "master",
        on(
            "master",
            edit(
                MASTER_FILE,
                lambda ls: [
                    ls.__setitem__(k, ",".join(f'"{c}"' for c in ls[k].split(",")))
                    for k in range(MASTER_HEADER_LINE - 1, len(ls))
                ],
            ),
        ),
    ),
    Case(
        "master, comment line among the data",
        "master",
        on("master", edit(MASTER_FILE, lambda ls: ls.insert(MASTER_ROW, "# pause"))),
    ),
    Case(
        "master, CR-only line ends",
        "master",
        on("master", replace_bytes(MASTER_FILE, b"\n", b"\r")),
    ),
    Case(
        "master, units in brackets",
        "master",
        on("master", edit(MASTER_FILE, header_at(MASTER_HEADER_LINE, "Time [min],E(t) [Pa]"))),
    ),
    Case(
        "master, time in s",
        "master",
        on(
            "master",
            edit(
                MASTER_FILE,
                lambda ls: (
                    scale_cells(range(MASTER_HEADER_LINE + 1, len(ls) + 1), (0,), 60.0)(ls),
                    header_at(MASTER_HEADER_LINE, "Time (s),E(t) (Pa)")(ls),
                ),
            ),
        ),
    ),
    Case(
        "master, UTF-8 byte order mark",
        "master",
        on(
            "master",
            lambda w, c: (w / MASTER_FILE).write_bytes(
                b"\xef\xbb\xbf" + (w / MASTER_FILE).read_bytes()
            ),
        ),
    ),
    Case(
        "shift factors, units row under the names",
        "master",
        on(
            "master",
            edit(
                SHIFT_FILE,
                lambda ls: (
                    header_at(SHIFT_HEADER_LINE, "temperature,log10_aT,log10_aT_std")(ls),
                    ls.insert(SHIFT_HEADER_LINE, "C, -, -"),
                ),
            ),
        ),
    ),
    Case(
        "shift factors, CR-only line ends",
        "master",
        on("master", replace_bytes(SHIFT_FILE, b"\n", b"\r")),
    ),
]


def params(cases):
    return [pytest.param(c, id=c.name) for c in cases]


# --------------------------------------------------------------------------- segments
# Read by the segment reader through tests/test_corpus.py's harness (same base, same run).
SEG = seg_corpus.seg()
SEG_HEADER = seg_corpus.HEADER
SEG_FIRST = seg_corpus.FIRST_DATA


def _half_in_pa(lines):
    half = (SEG_FIRST + len(lines)) // 2
    for k in range(half - 1, len(lines)):
        cells = lines[k].split(",")
        cells[3] = repr(float(cells[3]) * 1e6)
        lines[k] = ",".join(cells)


def _pre_trigger(lines):
    rows = [f"{-0.2 * k:.1f},183.95,0,0" for k in range(5, 0, -1)]
    lines[SEG_FIRST - 1 : SEG_FIRST - 1] = rows


SEG_BAD = [
    Case(
        "seg: time in ms under an s header",
        "segment",
        edit(SEG, seg_corpus.scale_column(0, 1e3, SEG_HEADER)),
        "column 'time'",
        "rise time",
    ),
    Case(
        "seg: half its rows in Pa under an MPa header",
        "segment",
        edit(SEG, _half_in_pa),
        "row ",
        "jumps",
    ),
]


def _long_in_pa_from(line):
    def fn(lines):
        for k in range(line - 1, len(lines)):
            cells = lines[k].split(",")
            cells[2] = repr(float(cells[2]) * 1e6)
            lines[k] = ",".join(cells)

    return fn


SEG_BAD.append(
    Case(
        "long: rows in Pa from the middle of a segment on",
        "long",
        seg_corpus.long_edit(_long_in_pa_from(60)),
        "row 60",
        "jumps",
    )
)
SEG_GOOD = [
    Case("seg: CR-only line ends", "segment", replace_bytes(SEG, b"\n", b"\r")),
    Case(
        "seg: time in ms",
        "segment",
        edit(SEG, seg_corpus.scale_column(0, 1e3, SEG_HEADER.replace("[s]", "[ms]"))),
    ),
    Case(
        "seg: time in h",
        "segment",
        edit(SEG, seg_corpus.scale_column(0, 1 / 3600, SEG_HEADER.replace("[s]", "[h]"))),
    ),
    Case(
        "seg: units in parentheses, time (s)",
        "segment",
        edit(SEG, seg_corpus.header(SEG_HEADER.replace("[", "(").replace("]", ")"))),
    ),
    Case("seg: pre-trigger rows with negative time", "segment", edit(SEG, _pre_trigger)),
    Case(
        "long: units in parentheses",
        "long",
        seg_corpus.long_edit(
            seg_corpus.long_header("segment,time (s),modulus (MPa),temperature (degC)")
        ),
    ),
]


BAD = FREQ_BAD + MASTER_BAD + CONFIG_BAD + CONFIG_FILE_BAD
GOOD = FREQ_GOOD + MASTER_GOOD

# --------------------------------------------------------------------------- harness

_BASE: dict = {}


def base_dataset(tmp_path: Path) -> tuple[Path, dict]:
    if "dir" not in _BASE:
        base = Path(tempfile.mkdtemp(prefix="corpus-formats-")) / "work"
        (base / "sweeps").mkdir(parents=True)
        for name in SWEEP_FILES:
            shutil.copy(SWEEPS / name, base / "sweeps" / name)
        shutil.copy(MASTER / "master_curve.csv", base / MASTER_FILE)
        shutil.copy(MASTER / "shift_factors.csv", base / SHIFT_FILE)
        shutil.copy(REPO / "data/raw/virtual_nafion/temperature_sweep.csv", base / "sweep.csv")
        _BASE["dir"] = base
        config = yaml.safe_load((REPO / "config.yaml").read_text())
        config["stages"].update(strips=False, membrane=False)
        config["evaluation"]["truth"] = None
        config["dataset"].update(format="frequency", temperature_sweep=None)
        _BASE["config"] = config
    work = tmp_path / "work"
    shutil.copytree(_BASE["dir"], work)
    config = copy.deepcopy(_BASE["config"])
    use("frequency")(work, config)
    config["dataset"]["temperature_sweep"] = str(work / "sweep.csv")
    return work, config
