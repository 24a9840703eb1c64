"""The exported FE cards read back, and the FElupe cross-check, as figures to quote.

For each workflow run directory given (``--runs DIR ...``, default this checkout; e.g. a
``snakemake --directory DIR`` run of another config) the cards of ``results/prony/`` are read
back by the independent readers of ``tests/test_card_exports.py`` and their log10 a(T) compared
with the run's own law (prony.json) at 20 temperatures across its shift factors; the same
for the run's card with the shift law replaced by the tests' piecewise law (Arrhenius below
110 degC, WLF above), the route such a law takes. Then the FElupe comparison of
``tests/test_felupe_crosscheck.py`` (``--felupe``): the largest difference of the stress
histories, relative to the peak, per case and step factor.

    .venv/bin/python benchmarks/crosscheck_cards.py --runs . /tmp/wlf_run --felupe

Prints a table; writes nothing (the compiled UTRS goes to a temporary directory).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import test_card_exports as readers  # noqa: E402

from smpvisco.identification.card_exports.abaqus import abaqus_card, abaqus_utrs  # noqa: E402
from smpvisco.identification.card_exports.ansys import ansys_card  # noqa: E402
from smpvisco.identification.card_exports.context import ExportContext  # noqa: E402
from smpvisco.identification.card_exports.lsdyna import lsdyna_card  # noqa: E402
from smpvisco.identification.card_exports.plain import plain_card  # noqa: E402
from smpvisco.identification.prony import PronySeries  # noqa: E402


def card_errors(texts: dict, law, T, *, kelvin_lsdyna: bool, workdir: Path) -> dict:
    """Largest |log10 a| error of each card (decades) at temperatures T."""
    law_values = np.asarray(law.log10a(T))
    out = {}
    blocks = readers.read_abaqus(texts["abaqus"])
    if "*TRS, DEFINITION=USER" in blocks:
        gfortran = shutil.which("gfortran")
        if gfortran is None:
            out["abaqus (UTRS)"] = float("nan")
        else:
            shift = readers.run_utrs(gfortran, texts["utrs"], workdir, T, dtemp=0.0)
            out["abaqus (UTRS)"] = np.abs(np.log10(shift[:, 1]) - law_values).max()
    else:
        route = next(k for k in blocks if k.startswith("*TRS")).split("=")[1].lower()
        out[f"abaqus ({route})"] = np.abs(readers.abaqus_log10a(blocks, T) - law_values).max()
    tables, offset = readers.read_ansys(texts["ansys"])
    out[f"ansys ({tables['SHIFT'][0][5]})"] = np.abs(
        readers.ansys_log10a(tables, offset, T) - law_values
    ).max()
    rows = readers.read_lsdyna(texts["lsdyna"])
    out["ls-dyna"] = np.abs(readers.lsdyna_log10a(rows, T, kelvin_lsdyna) - law_values).max()
    card = json.loads(texts["json"])
    table = card["shift"]["table"]
    spline = readers.CubicHermiteSpline(table["T_C"], table["log10_a"], table["dlog10a_dT_per_C"])
    out["json table"] = np.abs(spline(T) - law_values).max()
    return out


def run_cards(run: Path):
    """(series, context temperatures, texts) of a workflow run's written cards."""
    prony = run / "results/prony"
    series = PronySeries.load_json(prony / "prony.json")
    T = pd.read_csv(run / "results/mastercurve/shift_factors.csv")["temperature_C"]
    texts = {
        "abaqus": (prony / "abaqus_viscoelastic.inp").read_text(),
        "utrs": (prony / "abaqus_utrs.f").read_text(),
        "ansys": (prony / "ansys_prony.mac").read_text(),
        "lsdyna": (prony / "lsdyna_mat076.k").read_text(),
        "json": (prony / "card.json").read_text(),
    }
    return series, (float(T.min()), float(T.max())), texts


def made_cards(series, T_range):
    context = ExportContext(*T_range, dataset="piecewise variant", card_route="as the run")
    return {
        "abaqus": abaqus_card(series, context),
        "utrs": abaqus_utrs(series, context),
        "ansys": ansys_card(series, context),
        "lsdyna": lsdyna_card(series, context),
        "json": json.dumps(plain_card(series, context)),
    }


def print_errors(label, series, T_range, texts, workdir):
    T = np.linspace(*T_range, 20)
    errors = card_errors(
        texts,
        series.shift,
        T,
        kelvin_lsdyna=getattr(series.shift, "kind", "") == "arrhenius",
        workdir=workdir,
    )
    law = getattr(series.shift, "kind", type(series.shift).__name__)
    print(f"{label} (law {law}, {T_range[0]:.1f}-{T_range[1]:.1f} degC, 20 temperatures):")
    for name, err in errors.items():
        print(f"    {name:>18}: max |log10 a error| {err:.2e} decades")


def felupe_figures():
    import test_felupe_crosscheck as fx

    series = fx.card_series()
    for T in (100.0, 120.0, 140.0):
        ours, fe = fx.strip_and_felupe(series, fx.relaxation(T), 0.25)
        print(
            f"FElupe relaxation at {T:.0f} degC, step factor 0.25: max difference "
            f"{fx.relative_difference(ours, fe):.2e} of the peak {fe.max():.4f} MPa "
            f"(end {fe[-1]:.4f} MPa)",
            flush=True,
        )
    for f in (0.5, 0.25):
        ours, fe = fx.strip_and_felupe(series, fx.ramp_under_fixed_strain(), f)
        print(
            f"FElupe 100->140 degC ramp at fixed strain, step factor {f}: max difference "
            f"{fx.relative_difference(ours, fe):.2e} of the peak {fe.max():.4f} MPa "
            f"(end {fe[-1]:.4f} MPa)",
            flush=True,
        )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", default=[str(ROOT)])
    parser.add_argument("--felupe", action="store_true", help="also the FElupe comparison")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        for k, run in enumerate(args.runs):
            series, T_range, texts = run_cards(Path(run))
            work = Path(tmp) / f"run{k}"
            work.mkdir()
            print_errors(f"{run}: shipped card", series, T_range, texts, work)
            piecewise = PronySeries(**{**series.__dict__, "shift": readers.PiecewiseShift()})
            work = Path(tmp) / f"piecewise{k}"
            work.mkdir()
            print_errors(
                f"{run}: the same moduli, piecewise law",
                piecewise,
                T_range,
                made_cards(piecewise, T_range),
                work,
            )
    if args.felupe:
        felupe_figures()


if __name__ == "__main__":
    main()
