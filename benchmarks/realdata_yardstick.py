"""Real measurements as the yardstick: shift factors, consistency, N and roughness per dataset.

For each config (default: every shipped example and pyvisco's examples) it prints

- the shift factors beside pyvisco's own (pyvisco's Eplexor sweeps, when pyvisco is
  installed: requirements-bench*.txt) and the mean mismatch of adjacent isotherms after
  shifting, log10 E' and log10 E'' in their overlap, for ours and for pyvisco's factors;
- the Kramers-Kronig check (fit E' alone, E'' alone, predict the other) on frequency data;
- N chosen on the measured points at their noise (the discrepancy principle), the RMS at
  that N against the noise, and the roughness of the card's moduli: the card as the
  workflow builds it now (``prony_least_squares`` of the config), the card at the N chosen
  on the measurements, and a Tikhonov spectrum (GCV).

    .venv/bin/python benchmarks/realdata_yardstick.py [--config FILE ...] [--figures DIR]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from bench_identification import ingested_and_shifted, load_config  # noqa: E402

from smpvisco.identification.card_choice import card_from_config  # noqa: E402
from smpvisco.identification.kramers_kronig import kramers_kronig_check  # noqa: E402
from smpvisco.identification.n_choice import (  # noqa: E402
    AutoTerms,
    choose_n_on_measurements,
    choose_n_terms,
    n_range,
    roughness,
)
from smpvisco.identification.shift.function import ShiftFunction  # noqa: E402
from smpvisco.identification.superposition import (  # noqa: E402
    adjacent_mismatch,
    noise_level,
    scatter_noise,
    shifted,
)
from smpvisco.identification.tikhonov import tikhonov_spectrum  # noqa: E402
from smpvisco.reporting.consistency_plots import kramers_kronig_figure  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = (
    "config.yaml",
    "tests/config.virtual_acrylate.yaml",
    "tests/config.virtual_wlf.yaml",
    "tests/config.virtual_wlf_master.yaml",
    "tests/config.virtual_nafion_frequency.yaml",
    "benchmarks/config.pyvisco_eplexor.yaml",
)


def _mismatch_line(name, table):
    means = table[["rms_log10_storage", "rms_log10_loss"]].mean()
    pairs = len(table)
    return f"  {name:10s} E' {means.iloc[0]:.4f}  E'' {means.iloc[1]:.4f}  ({pairs} pairs)"


def compare_with_pyvisco(frame, factors, figures=None):
    try:
        from bench_pyvisco import pyvisco_once
    except ImportError:
        return
    try:
        _, theirs = pyvisco_once()
    except ImportError:
        print("  (pyvisco not installed: make bench-pyvisco installs it)")
        return
    ours = dict(zip(factors["segment"].astype(str), factors["log10_aT"], strict=True))
    order = factors.sort_values("temperature_C")["segment"].astype(str).tolist()
    theirs = theirs.sort_values("T").reset_index(drop=True)
    pv = {seg: float(theirs.loc[k, "log_aT"]) for k, seg in enumerate(order)}
    print("  shift factors log10 aT: T [degC], ours, pyvisco")
    for k, seg in enumerate(order):
        T = float(factors.set_index(factors["segment"].astype(str)).loc[seg, "temperature_C"])
        print(f"    {T:8.2f} {ours[seg]:9.3f} {theirs.loc[k, 'T']:8.1f} {pv[seg]:9.3f}")
    print("  adjacent-isotherm mismatch after shifting (RMS log10 in the overlap):")
    print(_mismatch_line("ours", adjacent_mismatch(shifted(frame, ours))))
    print(_mismatch_line("pyvisco", adjacent_mismatch(shifted(frame, pv))))


def measured_points(cfg, shifted_result):
    mf = shifted_result.master_frequency
    if mf is not None and len(mf):
        return "frequency", mf
    return "time", shifted_result.master_curve


def n_report(cfg, shifted_result, lt, lE):
    fit = shifted_result.shift_fit
    shift = ShiftFunction.from_dict(fit[fit["selected"]])
    card = card_from_config(
        lt,
        lE,
        shift,
        cfg["mastercurve"]["T_ref"],
        config=cfg,
        master_frequency=shifted_result.master_frequency,
    )
    s = card.series
    before = roughness(np.asarray(s.E))
    domain, points = measured_points(cfg, shifted_result)
    if domain == "frequency":
        lw = points["log10_omega_reduced"].to_numpy(float)
        ys, yl = points["log10_storage"].to_numpy(float), points["log10_loss"].to_numpy(float)
        noise = noise_level(points)
        n_values = n_range(-lw, 2.0, 2)
        choice = choose_n_on_measurements(lw, ys, yl, noise, n_values)
        smooth = tikhonov_spectrum(lw, ys, yl)
    else:
        x = points["log10_t_reduced"].to_numpy(float)
        y = points["log10_E"].to_numpy(float)
        noise = scatter_noise(x, y)
        n, curve = choose_n_terms(x, y, AutoTerms(criterion="discrepancy"))
        rms = dict(curve)[n]
        print(
            f"  N: card now {card.metrics.get('n_terms')} (roughness {before:.2f}); on the "
            f"measurements N = {n} (discrepancy), RMS {rms:.4f} against noise {noise:.4f} "
            f"({'reached' if rms <= 1.1 * noise else 'plateau'})"
        )
        return domain, points
    summary = choice.summary()
    print(
        f"  N: card now {card.metrics.get('n_terms')} (roughness {before:.2f}); on the "
        f"measurements N = {summary['n_terms']} ({summary['criterion']}), RMS "
        f"{summary['rms_at_n']:.4f} against noise {noise:.4f} "
        f"({'reached' if summary['reached_noise'] else 'plateau'}), roughness "
        f"{summary['roughness_log10']:.2f}"
        + (
            f"; Tikhonov (GCV) RMS {smooth.rms_log10:.4f}, roughness {smooth.roughness_log10:.2f}"
            if smooth is not None
            else ""
        )
    )
    return domain, points


def run(path, figures=None):
    cfg = load_config(ROOT / path)
    print(f"\n== {path} ({cfg['dataset']['format']}, {cfg['dataset']['path']})")
    frame, result = ingested_and_shifted(cfg)
    lt, lE = result.master_arrays
    if cfg["dataset"]["name"] == "pyvisco_eplexor":
        compare_with_pyvisco(frame, result.factors, figures)
    domain, points = n_report(cfg, result, lt, lE)
    if domain == "frequency":
        check = kramers_kronig_check(
            points["log10_omega_reduced"], points["log10_storage"], points["log10_loss"]
        )
        if figures:
            fig = kramers_kronig_figure(
                points["log10_omega_reduced"],
                points["log10_storage"],
                points["log10_loss"],
                check,
                title=cfg["dataset"]["name"],
            )
            fig.savefig(Path(figures) / f"kramers_kronig_{cfg['dataset']['name']}.png", dpi=100)
        a, b = check["from_storage"], check["from_loss"]
        print(
            f"  Kramers-Kronig: E' alone fits to {a['fit_rms_log10']:.4f}, implies E'' "
            f"{a['predicted_rms_log10']:.3f} off; E'' alone fits to {b['fit_rms_log10']:.4f}, "
            f"implies E' {b['predicted_rms_log10']:.3f} off: "
            f"{'consistent' if check['consistent'] else 'INCONSISTENT'}"
        )


def user_master_check(figures=None):
    """pyvisco's freq_user_master.csv (its units row skipped here by pandas): the
    Kramers-Kronig check, and its figure when ``figures`` names a folder."""
    import pandas as pd

    path = ROOT / "tests" / "data" / "pyvisco" / "freq_user_master.csv"
    frame = pd.read_csv(path, skiprows=[1], skipinitialspace=True, encoding="utf-8-sig")
    lw = np.log10(2 * np.pi * frame["f"].to_numpy(float))
    ys, yl = np.log10(frame["E_stor"].to_numpy(float)), np.log10(frame["E_loss"].to_numpy(float))
    check = kramers_kronig_check(lw, ys, yl)
    a, b = check["from_storage"], check["from_loss"]
    print(f"\n== {path.relative_to(ROOT)} (master curve at -5 degC)")
    print(
        f"  Kramers-Kronig: E' alone fits to {a['fit_rms_log10']:.4f}, implies E'' "
        f"{a['predicted_rms_log10']:.3f} off; E'' alone fits to {b['fit_rms_log10']:.4f}, "
        f"implies E' {b['predicted_rms_log10']:.3f} off: "
        f"{'consistent' if check['consistent'] else 'INCONSISTENT'}"
    )
    if figures:
        fig = kramers_kronig_figure(lw, ys, yl, check, title="pyvisco freq_user_master.csv")
        fig.savefig(Path(figures) / "kramers_kronig_pyvisco_user_master.png", dpi=100)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", nargs="*", default=list(CONFIGS))
    parser.add_argument("--figures", default=None)
    args = parser.parse_args(argv)
    if args.figures:
        Path(args.figures).mkdir(parents=True, exist_ok=True)
    user_master_check(args.figures)
    for path in args.config:
        run(path, args.figures)


if __name__ == "__main__":
    main()
