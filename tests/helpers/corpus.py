"""The bad-input corpus: the valid base dataset, the cases that change one thing in it
(``BAD``: refused, ``GOOD``: accepted) and the checks a run makes before its first job.
Used by tests/test_corpus.py (every case) and tests/test_reliability.py (a sample,
through Snakemake)."""

from __future__ import annotations

import copy
import shutil
from dataclasses import dataclass
from pathlib import Path

import yaml
from snakemake.utils import validate

from smpvisco.analysis.checks.inputs import validate_run_inputs
from smpvisco.identification.dataset import load_dataset

REPO = Path(__file__).resolve().parents[2]
SHIPPED = REPO / "data/raw/virtual_nafion"
BASE_FILES = ("segment_01_190C.csv", "segment_02_184C.csv", "segment_03_178C.csv")
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
HEADER = "time [s],temperature [degC],strain [%],stress [MPa]"
FIRST_DATA = 11  # editor line of the first data row in the shipped segment files
ROW = 300  # a row in the hold


@dataclass(frozen=True)
class Case:
    name: str
    kind: str  # segment | long | sweep | config
    mutate: object  # callable(workdir: Path, config: dict) -> None
    where: str = ""  # expected in the first line (row/column/key); "" for accepted cases
    problem: str = ""  # regex expected in the first line


def _lines(path):
    return path.read_text().splitlines()


def _write(path, lines):
    path.write_text("\n".join(lines) + "\n")


def seg(name="segment_02_184C.csv"):
    return Path("relaxation") / name


def edit(rel, fn):
    def mutate(work, config):
        path = work / rel
        lines = _lines(path)
        fn(lines)
        _write(path, lines)

    return mutate


def cell(line, column, value):
    def fn(lines):
        cells = lines[line - 1].split(",")
        cells[column] = value
        lines[line - 1] = ",".join(cells)

    return fn


def header(text):
    def fn(lines):
        lines[FIRST_DATA - 2] = text

    return fn


def meta(old, new):
    def fn(lines):
        k = next(i for i, s in enumerate(lines) if s.startswith(old))
        lines[k] = new

    return fn


def set_config(path, value):
    def mutate(work, config):
        node = config
        keys = path.split(".")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value

    return mutate


def use_long(work, config):
    config["dataset"].update(format="long", path=str(work / "long.csv"))


def long_header(text):
    def fn(lines):
        lines[0] = text

    return fn


def long_edit(fn):
    def mutate(work, config):
        use_long(work, config)
        edit("long.csv", fn)(work, config)

    return mutate


def sweep_edit(fn):
    return edit("sweep.csv", fn)


def remove(rel):
    def mutate(work, config):
        (work / rel).unlink()

    return mutate


def chain(*mutations):
    def mutate(work, config):
        for m in mutations:
            m(work, config)

    return mutate


def reverse_data(lines):
    lines[FIRST_DATA - 1 :] = lines[FIRST_DATA - 1 :][::-1]


def scale_column(column, factor, unit_header):
    def fn(lines):
        lines[FIRST_DATA - 2] = unit_header
        for k in range(FIRST_DATA - 1, len(lines)):
            cells = lines[k].split(",")
            cells[column] = repr(float(cells[column]) * factor)
            lines[k] = ",".join(cells)

    return fn


def add_column(lines):
    lines[FIRST_DATA - 2] += ",force [N],operator"
    for k in range(FIRST_DATA - 1, len(lines)):
        lines[k] += ",0.5,anna"


def sweep_cell(line, column, value):
    return sweep_edit(cell(line, column, value))


S = "segment"
BAD = [
    Case(
        "seg: missing stress column",
        S,
        edit(seg(), header(HEADER.rsplit(",", 1)[0])),
        "column 'stress'",
        "missing column",
    ),
    Case(
        "seg: unknown time unit",
        S,
        edit(seg(), header(HEADER.replace("[s]", "[d]"))),  # h and ms are read (formats corpus)
        "column 'time'",
        "unknown unit 'd'",
    ),
    Case(
        "seg: ambiguous mpa",
        S,
        edit(seg(), header(HEADER.replace("MPa", "mpa"))),
        "column 'stress'",
        "ambiguous unit 'mpa'",
    ),
    Case(
        "seg: millipascal",
        S,
        edit(seg(), header(HEADER.replace("MPa", "mPa"))),
        "column 'stress'",
        "ambiguous unit 'mPa'",
    ),
    Case(
        "seg: no unit",
        S,
        edit(seg(), header(HEADER.replace(" [degC]", ""))),
        "column 'temperature'",
        "no unit given",
    ),
    Case(
        "seg: duplicate column",
        S,
        edit(seg(), header(HEADER + ",time [s]")),
        "column 'time'",
        "duplicate column",
    ),
    Case("seg: text cell", S, edit(seg(), cell(ROW, 3, "abc")), f"row {ROW}", "non-numeric"),
    Case("seg: empty cell", S, edit(seg(), cell(ROW, 1, "")), f"row {ROW}", "missing value"),
    Case("seg: nan cell", S, edit(seg(), cell(ROW, 2, "nan")), f"row {ROW}", "missing value"),
    Case("seg: inf cell", S, edit(seg(), cell(ROW, 3, "inf")), f"row {ROW}", "missing value"),
    Case(
        "seg: 5M-character cell",
        S,
        edit(seg(), cell(ROW, 3, "9" * 5 + "x" * 5_000_000)),
        f"row {ROW}",
        r"\(5000005 characters\)",
    ),
    Case(
        "seg: short row",
        S,
        edit(seg(), lambda ls: ls.__setitem__(ROW - 1, "1,2")),
        f"row {ROW}",
        "2 fields where the header has 4",
    ),
    Case(
        "seg: long row",
        S,
        edit(seg(), lambda ls: ls.__setitem__(ROW - 1, ls[ROW - 1] + ",1")),
        f"row {ROW}",
        "5 fields",
    ),
    Case(
        "seg: repeated time",
        S,
        edit(seg(), lambda ls: cell(ROW, 0, ls[ROW - 2].split(",")[0])(ls)),
        f"row {ROW}",
        "appears twice",
    ),
    Case(
        "seg: negative time in first row",
        S,
        edit(seg(), cell(FIRST_DATA, 0, "-0.2")),
        f"row {FIRST_DATA}",
        "negative time",
    ),
    Case(
        "seg: negative stress",
        S,
        edit(seg(), cell(ROW, 3, "-0.01")),
        f"row {ROW}",
        "non-positive modulus",
    ),
    Case("seg: stress 1e308", S, edit(seg(), cell(ROW, 3, "1e308")), f"row {ROW}", "not finite"),
    Case(
        "seg: overflow on conversion",
        S,
        edit(
            seg(), lambda ls: (header(HEADER.replace("MPa", "GPa"))(ls), cell(ROW, 3, "1e306")(ls))
        ),
        f"row {ROW}",
        "overflows",
    ),
    Case(
        "seg: second temperature",
        S,
        edit(seg(), cell(ROW, 1, "190.5")),
        f"row {ROW}",
        "more than one temperature",
    ),
    Case(
        "seg: set point 20 degC off",
        S,
        edit(seg(), meta("# temperature_setpoint", "# temperature_setpoint [degC]: 204")),
        "metadata 'temperature_setpoint'",
        r"set point 204.000 degC but .* averages 18[34]",
    ),
    Case(
        "seg: bad metadata number",
        S,
        edit(seg(), meta("# rise_time", "# rise_time [s]: quick")),
        "row 6",
        "not a number",
    ),
    Case(
        "seg: wrong format",
        S,
        edit(seg(), meta("# format", "# format: other/1")),
        "metadata",
        "is not",
    ),
    Case(
        "seg: zero strain",
        S,
        edit(seg(), lambda ls: [cell(k, 2, "0")(ls) for k in range(FIRST_DATA, len(ls) + 1)]),
        "column 'strain'",
        "hold strain is zero",
    ),
    Case(
        "seg: header only",
        S,
        edit(seg(), lambda ls: ls.__delitem__(slice(FIRST_DATA - 1, None))),
        f"row {FIRST_DATA - 1}",
        "no data rows",
    ),
    Case("seg: empty file", S, edit(seg(), lambda ls: ls.clear()), "", "empty file"),
    Case(
        "seg: duplicate segment id",
        S,
        edit(seg(), meta("# segment:", "# segment: 1")),
        "metadata 'segment'",
        "also used",
    ),
    Case(
        "seg: same temperature as a neighbour",
        S,
        edit(
            seg(),
            lambda ls: (
                [cell(k, 1, "190.000")(ls) for k in range(FIRST_DATA, len(ls) + 1)]
                + [meta("# temperature_setpoint", "# temperature_setpoint [degC]: 190")(ls)]
            ),
        ),
        "",
        "same temperature",
    ),
    Case(
        "seg: only one segment",
        S,
        chain(remove(seg("segment_01_190C.csv")), remove(seg("segment_03_178C.csv"))),
        "",
        "only one segment",
    ),
    Case(
        "seg: not UTF-8",
        S,
        lambda w, c: (w / seg()).write_bytes(b"\xff\xfe\x00bad"),
        "row 1",
        "not UTF-8",
    ),
    Case(
        "seg: unknown column role in config",
        S,
        set_config("dataset.columns", {"modulus": "E"}),
        "",
        # refused by the schema here; by the reader if the schema admits any role name
        "Additional properties are not allowed \\('modulus'|unknown column role 'modulus'",
    ),
    Case(
        "long: missing segment column",
        "long",
        long_edit(long_header("time [s],modulus [MPa],temperature [degC]")),
        "column 'segment'",
        "missing column",
    ),
    Case("long: text modulus", "long", long_edit(cell(40, 3, "n/a")), "row 40", "non-numeric"),
    Case(
        "long: no unit",
        "long",
        long_edit(long_header("segment,time,modulus [MPa],temperature [degC]")),
        "column 'time'",
        "no unit given",
    ),
    Case(
        "long: header and config units disagree",
        "long",
        chain(long_edit(lambda ls: None), set_config("dataset.long_units", {"time": "min"})),
        "column 'time'",
        "unit 's' in the header but 'min' given",
    ),
    Case(
        "long: missing segment id",
        "long",
        long_edit(cell(40, 0, "")),
        "row 40",
        "missing segment id",
    ),
    Case(
        "long: repeated time",
        "long",
        long_edit(lambda ls: ls.__setitem__(40, ls[39])),
        "row 41",
        "appears twice",
    ),
    Case(
        "long: negative modulus",
        "long",
        long_edit(cell(40, 2, "-3")),
        "row 40",
        "non-positive modulus",
    ),
    Case("long: negative time", "long", long_edit(cell(40, 1, "-1")), "row 40", "negative time"),
    Case(
        "sweep: missing tan_delta",
        "sweep",
        sweep_edit(
            lambda ls: ls.__setitem__(
                next(i for i, s in enumerate(ls) if s.startswith("temperature")),
                "temperature [degC],storage_modulus [MPa],loss_modulus [MPa]",
            )
        ),
        "column 'tan_delta'",
        "missing column",
    ),
    Case("sweep: text cell", "sweep", sweep_cell(20, 1, "x"), "row 20", "non-numeric"),
    Case(
        "sweep: temperature backwards",
        "sweep",
        sweep_cell(20, 0, "0"),
        "row 20",
        "not strictly increasing",
    ),
    Case("sweep: negative storage", "sweep", sweep_cell(20, 1, "-5"), "row 20", "must be positive"),
    Case(
        "sweep: unknown unit",
        "sweep",
        sweep_edit(
            lambda ls: [
                ls.__setitem__(i, s.replace("storage_modulus [MPa]", "storage_modulus [psi]"))
                for i, s in enumerate(ls)
            ]
        ),
        "column 'storage_modulus'",
        "unknown unit 'psi'",
    ),
    Case(
        "sweep: wrong format",
        "sweep",
        sweep_edit(meta("# format", "# format: x/1")),
        "metadata",
        "is not",
    ),
    Case(
        "config: T_min above T_max",
        "config",
        set_config("dma.T_min", 200.0),
        "dma.T_min",
        "must be below dma.T_max",
    ),
    Case(
        "config: dT larger than the range",
        "config",
        set_config("dma.dT", 500.0),
        "dma.dT",
        "larger than the sweep range",
    ),
    Case(
        "config: T_ref outside the data",
        "config",
        set_config("mastercurve.T_ref", 120.0),
        "mastercurve.T_ref",
        "outside the segment temperatures",
    ),
    Case(
        "config: missing data folder",
        "config",
        set_config("dataset.path", "nowhere"),
        "dataset.path",
        "no such file",
    ),
    Case(
        "config: pattern matches nothing",
        "config",
        set_config("dataset.pattern", "*.txt"),
        "dataset.pattern",
        "no files matching",
    ),
    Case(
        "config: missing sweep file",
        "config",
        set_config("dataset.temperature_sweep", "x.csv"),
        "dataset.temperature_sweep",
        "no such file",
    ),
    Case(
        "config: missing truth file",
        "config",
        set_config("evaluation.truth", "t.yaml"),
        "evaluation.truth",
        "no such file",
    ),
    Case(
        "config: long format on a folder",
        "config",
        set_config("dataset.format", "long"),
        "dataset.path",
        "needs one table",
    ),
    Case(
        "config: truth not a mapping",
        "config",
        lambda w, c: (w / "truth.yaml").write_text("- 1\n"),
        "",
        "must be a mapping",
    ),
    Case(
        "config: script in dataset name",
        "config",
        set_config("dataset.name", "x</script><img src=x onerror=alert(1)>"),
        "name",
        "does not match",
    ),
    Case(
        "config: unknown long_units role",
        "config",
        set_config("dataset.long_units", {"strain": "-"}),
        "long_units",
        "Additional properties",
    ),
]

GOOD = [
    Case("extra columns", S, edit(seg(), add_column)),
    Case("unit spelled S", S, edit(seg(), header(HEADER.replace("[s]", "[S]")))),
    Case("unit spelled degc", S, edit(seg(), header(HEADER.replace("degC", "degc")))),
    Case("unit spelled MPA", S, edit(seg(), header(HEADER.replace("MPa", "MPA")))),
    Case("unit spelled kpa", S, edit(seg(), scale_column(3, 1e3, HEADER.replace("MPa", "kpa")))),
    Case("stress in Pa", S, edit(seg(), scale_column(3, 1e6, HEADER.replace("MPa", "Pa")))),
    Case("time in min", S, edit(seg(), scale_column(0, 1 / 60, HEADER.replace("[s]", "[min]")))),
    Case("strain as fraction", S, edit(seg(), scale_column(2, 0.01, HEADER.replace("%", "-")))),
    Case("descending time", S, edit(seg(), reverse_data)),
    Case(
        "CRLF line ends",
        S,
        lambda w, c: (w / seg()).write_bytes((w / seg()).read_bytes().replace(b"\n", b"\r\n")),
    ),
    Case(
        "UTF-8 byte order mark",
        S,
        lambda w, c: (w / seg()).write_bytes(b"\xef\xbb\xbf" + (w / seg()).read_bytes()),
    ),
    Case(
        "comment and blank line among the data",
        S,
        edit(seg(), lambda ls: ls.insert(ROW, "# operator: door opened") or ls.insert(ROW, "")),
    ),
    Case(
        "quoted header cells", S, edit(seg(), header(",".join(f'"{c}"' for c in HEADER.split(","))))
    ),
    Case(
        "columns and units from config",
        S,
        chain(
            *(edit(seg(name), header("t,Temp [degC],eps [%],sig")) for name in BASE_FILES),
            set_config(
                "dataset.columns",
                {"time": "t", "temperature": "Temp", "strain": "eps", "stress": "sig"},
            ),
            set_config("dataset.units", {"time": "s", "stress": "MPa"}),
        ),
    ),
    Case(
        "set point 2 degC off (thermocouple offset)",
        S,
        edit(seg(), meta("# temperature_setpoint", "# temperature_setpoint [degC]: 186")),
    ),
    Case(
        "long table, extra columns",
        "long",
        long_edit(
            lambda ls: [
                ls.__setitem__(i, s + (",note" if i == 0 else ",x")) for i, s in enumerate(ls)
            ]
        ),
    ),
    Case(
        "long table, rows shuffled",
        "long",
        long_edit(lambda ls: ls.__setitem__(slice(1, None), ls[1:][::-1])),
    ),
    Case(
        "long table, units in config",
        "long",
        chain(
            long_edit(long_header("segment,time,modulus,temperature")),
            set_config(
                "dataset.long_units", {"time": "s", "modulus": "MPa", "temperature": "degC"}
            ),
        ),
    ),
    Case("dataset name with mathtext", "config", set_config("dataset.name", "$T_g$ run 2")),
]

CASES = BAD + GOOD


_BASE_CACHE: dict = {}


def _build_base(work: Path) -> None:
    (work / "relaxation").mkdir(parents=True)
    for name in BASE_FILES:
        shutil.copy(SHIPPED / "relaxation" / name, work / "relaxation" / name)
    shutil.copy(SHIPPED / "temperature_sweep.csv", work / "sweep.csv")
    shutil.copy(REPO / "data/reference/virtual_nafion.yaml", work / "truth.yaml")
    frame, _ = load_dataset(work / "relaxation", "segments")
    rows = [
        f"{r.segment},{r.time_s!r},{r.modulus_MPa!r},{r.temperature_C!r}"
        for r in frame.itertuples()
    ]
    _write(work / "long.csv", ["segment,time [s],modulus [MPa],temperature [degC]", *rows])


def base_dataset(tmp_path: Path) -> tuple[Path, dict]:
    """A fresh copy of the valid base dataset in ``tmp_path/work`` and its config."""
    if "dir" not in _BASE_CACHE:
        import tempfile

        _BASE_CACHE["dir"] = Path(tempfile.mkdtemp(prefix="corpus-base-")) / "work"
        _build_base(_BASE_CACHE["dir"])
        _BASE_CACHE["config"] = yaml.safe_load((REPO / "config.yaml").read_text())
    work = tmp_path / "work"
    shutil.copytree(_BASE_CACHE["dir"], work)
    config = copy.deepcopy(_BASE_CACHE["config"])
    config["dataset"].update(
        path=str(work / "relaxation"), temperature_sweep=str(work / "sweep.csv")
    )
    config["evaluation"]["truth"] = str(work / "truth.yaml")
    config["mastercurve"]["T_ref"] = 184.0
    return work, config


def segment_only(frame):
    """The frame with its segment labels as text (labels compare as written)."""
    return frame.assign(segment=frame["segment"].astype(str))


def checks_before_first_job(work, config, config_changed=True):
    """What a run checks before its first job: the schema, the config rules, the inputs
    (the schema check, the slow part, only when the case changed the config)."""
    if config_changed:
        validate(config, schema=str(SCHEMA))
    stamp = validate_run_inputs(config)
    dataset = config["dataset"]
    frame, _ = load_dataset(dataset["path"], dataset["format"], {**dataset, **config["ingest"]})
    return stamp, frame
