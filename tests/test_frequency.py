"""Tests of the own-data inputs: instrument tables (CSV, xlsx), wrong-domain detection, an
already shifted master curve, frequency sweeps (joint shifting, joint Prony fit), and the
agreement of the time- and frequency-domain cards of the same virtual specimen."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.core.errors import InputError
from smpvisco.identification import card_choice
from smpvisco.identification.formats.by_format import ingest_by_format
from smpvisco.identification.formats.domain import check_frequency
from smpvisco.identification.formats.master_curve import read_master_curve
from smpvisco.identification.formats.role_table import find_column, numeric, read_table
from smpvisco.identification.formats.sweeps import read_frequency_sweeps
from smpvisco.identification.frequency_prony import fit_frequency_prony
from smpvisco.identification.shift.by_format import shift_by_format
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.synthetic import truth_file, truth_response, virtual

ROOT = Path(__file__).resolve().parents[1]
NAFION = ROOT / "data" / "reference" / "virtual_nafion.yaml"
WLF = ROOT / "data" / "reference" / "virtual_wlf.yaml"
SWEEPS = ROOT / "data" / "raw" / "virtual_nafion_sweeps"
MASTER = ROOT / "data" / "raw" / "virtual_wlf_master"


def _tree(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def test_shipped_sweeps_and_master_curve_are_what_the_generator_writes(tmp_path):
    virtual.generate_frequency_sweeps(NAFION, tmp_path / "sweeps")
    assert _tree(tmp_path / "sweeps") == _tree(SWEEPS)
    virtual.generate_master_curve(WLF, tmp_path / "master")
    assert _tree(tmp_path / "master") == _tree(MASTER)


# --------------------------------------------------------------------------- tables


def test_units_and_roles_from_instrument_headers(tmp_path):
    path = tmp_path / "export.csv"
    path.write_text(
        "# instrument: DMA\nFreq (rad/s),Temp. (K),Storage modulus (GPa),Loss modulus (kPa)\n"
        "1,300,1.5,200\n10,300,1.6,210\n"
    )
    t = read_table(path)
    assert find_column(t, "frequency") == "freq"
    assert numeric(t, "temp.", "temperature")[0] == pytest.approx(26.85)
    assert numeric(t, "storage modulus", "storage")[1] == pytest.approx(1600.0)
    assert numeric(t, "loss modulus", "loss")[0] == pytest.approx(0.2)
    path.write_text("frequency,E'\n1,2\n")
    with pytest.raises(InputError, match="column 'frequency': no unit given"):
        numeric(read_table(path), "frequency", "frequency")
    assert numeric(read_table(path), "frequency", "frequency", {"frequency": "Hz"})[
        0
    ] == pytest.approx(2 * np.pi)


def test_spreadsheet_with_a_title_block_reads_like_the_csv(tmp_path):
    csv = read_table(SWEEPS / "sweep_06_160C.csv")
    body = pd.DataFrame({c: pd.to_numeric(v) for c, v in csv.columns.items()})
    header = [f"{c} [{csv.units[c]}]" for c in csv.columns]
    path = tmp_path / "sweep.xlsx"
    with pd.ExcelWriter(path, engine="openpyxl") as writer:
        pd.DataFrame([["TA Instruments export"], ["Sample: virtual"]]).to_excel(
            writer, header=False, index=False
        )
        pd.DataFrame([header]).to_excel(writer, header=False, index=False, startrow=3)
        body.to_excel(writer, header=False, index=False, startrow=4)
    from_xlsx = read_frequency_sweeps([path])
    from_csv = read_frequency_sweeps([SWEEPS / "sweep_06_160C.csv"])
    np.testing.assert_allclose(from_xlsx["storage_MPa"], from_csv["storage_MPa"], rtol=1e-12)
    np.testing.assert_allclose(from_xlsx["omega_rad_s"], from_csv["omega_rad_s"], rtol=1e-12)


def test_frequency_data_read_as_time_are_refused(tmp_path):
    """A sweep with its frequency column labelled "time" (decade grid, E' rising)."""
    sweep = pd.read_csv(SWEEPS / "sweep_10_136C.csv", comment="#")
    path = tmp_path / "mislabelled.csv"
    path.write_text(
        "time [s],modulus [MPa]\n"
        + "".join(f"{f},{e}\n" for f, e in zip(sweep.iloc[:, 0], sweep.iloc[:, 2], strict=True))
    )
    with pytest.raises(InputError, match="rises with 'time'.*whole decades.*format: frequency"):
        read_master_curve(path)
    relaxation = pd.DataFrame({"time": sweep.iloc[:, 0], "storage": sweep.iloc[::-1, 2].values})
    with pytest.raises(InputError, match="falls with frequency"):
        check_frequency("x.csv", relaxation["time"] * 2 * np.pi, relaxation["storage"])


def test_mislabelled_segments_stop_before_shifting():
    sweep = pd.read_csv(SWEEPS / "sweep_10_136C.csv", comment="#")
    frame = pd.DataFrame(
        {
            "segment": 1,
            "temperature_C": 136.0,
            "time_s": sweep.iloc[:, 0],
            "modulus_MPa": sweep.iloc[:, 2],
        }
    )
    with pytest.raises(InputError, match="segment '1': the modulus rises"):
        shift_by_format(frame, "segments", {"T_ref": 136.0})


# --------------------------------------------------------------------------- master curve


def test_master_curve_input_recovers_the_wlf_truth():
    spec = truth_file.load_truth(WLF)
    frame, report = ingest_by_format(
        [str(MASTER / "master_curve.csv")], {"format": "master_curve"}, {}
    )
    assert report["domain"] == "time" and report["n_points"] == 151
    out = shift_by_format(
        frame,
        "master_curve",
        {"T_ref": 117.5, "polynomial_order": 3, "selected_fit": "best"},
        shift_factors=MASTER / "shift_factors.csv",
    )
    fit = out["shift_fit"]
    assert fit["selected"] == "wlf"
    # 20 factors with 0.01-decade noise: C1, C2 within 1 % (measured 0.08 %, 0.15 %)
    assert fit["wlf"]["C1"] == pytest.approx(spec.shift.C1, rel=0.01)
    assert fit["wlf"]["C2"] == pytest.approx(spec.shift.C2, rel=0.01)
    curve = out["master_curve"]
    t = 10.0 ** curve["log10_t_reduced"].to_numpy()
    truth = np.log10(truth_response.relaxation_modulus(spec, t, 117.5))
    # minutes and Pa converted: the curve is the truth to its 0.2 % noise (< 0.004 decade)
    assert np.max(np.abs(curve["log10_E"] - truth)) < 0.004


def test_master_curve_without_shift_factors_holds_at_T_ref_only():
    frame, _ = ingest_by_format([str(MASTER / "master_curve.csv")], {"format": "master_curve"}, {})
    out = shift_by_format(frame, "master_curve", {"T_ref": 117.5})
    assert out["metrics"]["shift_known"] is False
    assert ShiftFunction.from_dict(out["shift_fit"]["polynomial"]).log10a(50.0) == 0.0


# --------------------------------------------------------------------------- frequency


def _exact_frequency_master(tau, E, E_eq, log10_omega):
    x = 10.0 ** log10_omega[:, None] * tau[None, :]
    storage = E_eq + (x * x / (1 + x * x)) @ E
    loss = (x / (1 + x * x)) @ E
    return np.log10(storage), np.log10(loss)


def test_joint_fit_recovers_an_exact_series():
    tau = 10.0 ** np.linspace(3.0, -3.0, 7)
    E = np.array([1.0, 4.0, 10.0, 30.0, 60.0, 80.0, 20.0])
    lw = np.linspace(-4.0, 4.0, 81)
    storage, loss = _exact_frequency_master(tau, E, 0.5, lw)
    fit = fit_frequency_prony(lw, storage, loss, tau)
    # exact data on the grid: recovered to round-off of the NNLS solution
    np.testing.assert_allclose(fit.E, E, rtol=1e-7)
    assert fit.E_eq == pytest.approx(0.5, rel=1e-7)


@pytest.fixture(scope="module")
def nafion_both_domains():
    from smpvisco.identification.dataset import load_dataset
    from smpvisco.identification.shift.time_domain import shift_segments

    sweeps = read_frequency_sweeps(sorted(SWEEPS.glob("*.csv")))
    out = shift_by_format(sweeps, "frequency", {"T_ref": 160.0, "selected_fit": "polynomial"})
    segments, _ = load_dataset(ROOT / "data" / "raw" / "virtual_nafion" / "relaxation")
    timed = shift_segments(segments, T_ref=160.0)
    return out, timed


def test_frequency_shift_factors_against_truth(nafion_both_domains):
    out, _ = nafion_both_domains
    spec = truth_file.load_truth(NAFION)
    f = out["factors"]
    err = f["log10_aT"] - (spec.shift.log10a(f["temperature_C"]) - spec.shift.log10a(160.0))
    # measured: max 0.035, RMS 0.018 decades over 26 sweeps of 16 points with 0.5 % noise;
    # the time-domain gate on the shipped segments is 0.05 decades
    assert np.max(np.abs(err)) < 0.05
    z = err[f["log10_aT_std"] > 0] / f["log10_aT_std"][f["log10_aT_std"] > 0]
    # the reported uncertainty is of the right size: RMS z within a factor 2 of 1
    assert 0.5 < np.sqrt(np.mean(z**2)) < 2.0


def test_time_and_frequency_cards_of_one_specimen_agree(nafion_both_domains):
    """The least-squares card of the relaxation segments against the card fitted to the
    sweeps' E' and E'' jointly (what the workflow writes for each input)."""
    import yaml

    out, timed = nafion_both_domains
    shift = ShiftFunction.polynomial([0.0])
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["prony_least_squares"]["card"] = True
    tm = timed.master_curve
    t_card = card_choice.card_from_config(
        tm["log10_t_reduced"].to_numpy(), tm["log10_E"].to_numpy(), shift, 160.0, config=config
    )
    fm = out["master_curve"]
    f_card = card_choice.card_from_config(
        fm["log10_t_reduced"].to_numpy(),
        fm["log10_E"].to_numpy(),
        shift,
        160.0,
        config=config,
        master_frequency=out["master_frequency"],
    )
    assert f_card.metrics["fitted_to"] == "storage and loss moduli jointly"
    # joint fit to the sweeps' 0.5 % noise (0.0022 decade): both channels within 0.005
    assert f_card.metrics["frequency_rms_log10_storage"] < 0.005
    assert f_card.metrics["frequency_rms_log10_loss"] < 0.005
    lo = max(tm["log10_t_reduced"].min(), fm["log10_t_reduced"].min())
    hi = min(tm["log10_t_reduced"].max(), fm["log10_t_reduced"].max())
    t = 10.0 ** np.linspace(lo, hi, 400)
    d = np.log10(t_card.series.relaxation_modulus(t)) - np.log10(
        f_card.series.relaxation_modulus(t)
    )
    # issue target: RMS log10 E(t) <= 0.01 over the common span (measured 0.0024)
    assert np.sqrt(np.mean(d**2)) <= 0.01
    by_setpoint = [
        f.assign(T_set=f["temperature_C"].round()) for f in (timed.factors, out["factors"])
    ]
    common = by_setpoint[0].merge(by_setpoint[1], on="T_set", suffixes=("_t", "_f"))
    assert len(common) == 26
    diff = common["log10_aT_t"] - common["log10_aT_f"]
    sigma = np.hypot(common["log10_aT_std_t"], common["log10_aT_std_f"])
    # shift factors of the two domains within their joint uncertainty (3 sigma)
    assert np.all(np.abs(diff) <= 3.0 * sigma + 1e-12)


def test_frequency_master_curve_input_as_complex_modulus_and_tan_delta(tmp_path):
    """A frequency-domain master curve written as |E*| and tan d (rad/s, GPa): read, carried
    to the time domain by the dense joint fit, against the truth E(t)."""
    spec = truth_file.load_truth(WLF)
    omega = 10.0 ** np.linspace(-6.0, 8.0, 141)
    storage, loss = truth_response.dynamic_moduli(spec, omega, 117.5)
    path = tmp_path / "master.csv"
    path.write_text(
        "Angular frequency (rad/s),Complex modulus (GPa),Tan delta\n"
        + "".join(
            f"{w:.10g},{np.hypot(a, b) / 1e3:.10g},{b / a:.10g}\n"
            for w, a, b in zip(omega, storage, loss, strict=True)
        )
    )
    frame, report = ingest_by_format([str(path)], {"format": "master_curve"}, {})
    assert report["domain"] == "frequency"
    np.testing.assert_allclose(frame["storage_MPa"], storage, rtol=1e-8)
    out = shift_by_format(frame, "master_curve", {"T_ref": 117.5})
    curve = out["master_curve"]
    inner = curve["log10_t_reduced"].between(-7.0, 5.0)  # a decade in from the data's ends
    t = 10.0 ** curve.loc[inner, "log10_t_reduced"].to_numpy()
    truth = np.log10(truth_response.relaxation_modulus(spec, t, 117.5))
    # exact E*, 3 terms per decade: E(t) within 0.01 decade of the truth inside the span
    assert np.max(np.abs(curve.loc[inner, "log10_E"] - truth)) < 0.01
    assert out["metrics"]["shift_known"] is False
