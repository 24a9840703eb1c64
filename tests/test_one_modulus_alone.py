"""Sweeps of E'' alone or of |E*| alone: shifted on what is there, the card fitted to it,
and the modulus it implies compared with the virtual specimen's truth.

The specimen is the shipped virtual Nafion (every other isotherm, 12 degC apart, as
tests/test_storage_only.py does for E' alone) with the other columns removed; for |E*|
alone the column written is sqrt(E'^2 + E''^2) of the shipped sweeps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.identification.consistency import consistency_checks
from smpvisco.identification.formats.sweeps import read_frequency_sweeps
from smpvisco.identification.frequency_card import frequency_card
from smpvisco.identification.prony_fit import least_squares_from_config
from smpvisco.identification.shift.by_format import shift_by_format
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.sweep_noise import sweep_noise
from smpvisco.synthetic import virtual

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = ROOT / "data" / "raw" / "virtual_nafion_sweeps"
NAFION = ROOT / "data" / "reference" / "virtual_nafion.yaml"
T_REF = 160.0


def _one_modulus(folder: Path, channel: str):
    for path in sorted(SWEEPS.glob("*.csv"))[::2]:
        head = [line for line in path.read_text().splitlines() if line.startswith("#")]
        table = pd.read_csv(path, comment="#")
        if channel == "complex":
            table["complex_modulus [MPa]"] = np.hypot(
                table["storage_modulus [MPa]"], table["loss_modulus [MPa]"]
            )
        keep = {"loss": "loss_modulus [MPa]", "complex": "complex_modulus [MPa]"}[channel]
        table = table[["frequency [Hz]", "temperature [degC]", keep]]
        (folder / path.name).write_text("\n".join(head) + "\n" + table.to_csv(index=False))
    return read_frequency_sweeps(sorted(folder.glob("*.csv")))


@pytest.fixture(scope="module", params=["loss", "complex"])
def identified(request, tmp_path_factory):
    """(channel, frame, shift result, card) for E'' alone and |E*| alone."""
    channel = request.param
    frame = _one_modulus(tmp_path_factory.mktemp(channel), channel)
    out = shift_by_format(frame, "frequency", {"T_ref": T_REF, "selected_fit": "best"})
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    section = {**config["prony_least_squares"], "auto": {"criterion": "discrepancy"}}
    master = out["master_curve"]
    lt, lE = master["log10_t_reduced"].to_numpy(), master["log10_E"].to_numpy()
    lsq = least_squares_from_config(
        lt, lE, ShiftFunction.polynomial([0.0]), T_REF, section={**section, "refine_tau": False},
        prony=config["prony"],
    )  # fmt: skip
    card = frequency_card(lsq, out["master_frequency"], lt, section=section)
    return channel, frame, out, card


def _implied(card, omega):
    x = omega[:, None] * card.fit.tau[None, :]
    storage = card.fit.E_eq + (x * x / (1 + x * x)) @ card.fit.E
    return storage, (x / (1 + x * x)) @ card.fit.E


def _rms(a, b):
    return float(np.sqrt(np.mean((np.log10(a) - np.log10(b)) ** 2)))


def test_one_modulus_is_read_and_its_noise_reported(identified):
    channel, frame, _, _ = identified
    assert frame[f"{channel}_MPa"].notna().all()
    others = [c for c in ("storage_MPa", "loss_MPa") if c != f"{channel}_MPa"]
    assert all(frame[c].isna().all() for c in others)
    noise = sweep_noise(frame)["sweeps"]
    assert all(np.isfinite(s[f"noise_log10_{channel}"]) for s in noise)


def test_sweeps_are_shifted_on_the_one_modulus(identified):
    channel, _, out, _ = identified
    assert out["shift_fit"]["source"] == f"frequency sweeps, shifted on {channel} alone"
    spec = virtual.load_truth(NAFION)
    f = out["factors"]
    err = f["log10_aT"] - (spec.shift.log10a(f["temperature_C"]) - spec.shift.log10a(T_REF))
    # as for E' alone (tests/test_storage_only.py): every factor within 3 of its reported
    # standard deviations (0.005 decade floor at T_ref, std 0 there). Measured: E'' alone
    # at most 0.041 off (std up to 0.08); |E*| alone 0.18 at 46 degC, where |E*| ~ E' is
    # flat on the glassy plateau (std 0.18 there), within 0.045 elsewhere
    assert np.all(np.abs(err) <= 3.0 * f["log10_aT_std"] + 0.005)
    assert np.max(np.abs(err[f["temperature_C"] > 60.0])) < 0.05
    assert np.isfinite(out["master_curve"]["log10_E"]).all()


def test_card_fitted_to_the_one_modulus_implies_the_others(identified):
    channel, _, out, card = identified
    assert card.fit_to == channel
    record = card.record()
    assert record[f"rms_log10_{channel}"] is not None and record["rms_log10_storage"] is None
    spec = virtual.load_truth(NAFION)
    mf = out["master_frequency"]
    omega = 10.0 ** mf["log10_omega_reduced"].to_numpy()
    true_storage, true_loss = virtual.dynamic_moduli(spec, omega, T_REF)
    storage, loss = _implied(card, omega)
    if channel == "loss":
        # E'' carries no E_eq (no term of E'' holds it): the card's E_eq is 0 and what E''
        # determines is E' - E_eq. Measured 0.068 decades RMS against the truth's
        # E' - E_inf over the shifted points, most of it at the window's ends (E' there
        # depends on E'' outside the window); a card implying no E' at all (E' = E'', say)
        # is a decade off on the glassy side
        assert card.fit.E_eq == 0.0
        assert _rms(storage, true_storage - spec.E_inf) < 0.12
        assert _rms(loss, true_loss) < 2.0 * record["noise_log10"] + 0.005
    else:
        # |E*| = sqrt(E'^2 + E''^2) of the card fitted to the measured |E*| (0.002 decades
        # RMS, at the noise); the E' it implies is 0.004 decades from the truth (|E*| ~ E'
        # where tan delta is small), the E'' 0.16 (mostly at the glassy end, where E'' lies
        # 2-3 decades below |E*| and hardly changes it), as E' alone implies E'' to 0.16
        assert _rms(np.hypot(storage, loss), np.hypot(true_storage, true_loss)) < 0.01
        assert _rms(storage, true_storage) < 0.02
        assert _rms(loss, true_loss) < 0.25


def test_consistency_checks_use_the_measured_modulus(identified):
    channel, _, out, _ = identified
    record, _ = consistency_checks(out["master_frequency"], out["master_curve"])
    assert record["channels"] == [f"log10_{channel}"]
    assert "kramers_kronig" not in record  # needs E' and E''


@pytest.mark.slow
@pytest.mark.parametrize("channel", ["loss", "complex"])
def test_one_modulus_runs_to_a_card_by_config_alone(tmp_path, channel):
    """The workflow from the sweep files to the card and the consistency checks, nothing
    but a config (its ``dataset.path`` a folder of the one-modulus sweeps)."""
    import json

    from helpers.workflow import make_workdir, snakemake

    workdir = make_workdir(tmp_path / "run")
    (workdir / "sweeps").mkdir()
    _one_modulus(workdir / "sweeps", channel)
    (workdir / "one.yaml").write_text(
        "base: null\nstages: {strips: false, membrane: false, uncertainty: false}\n"
        f"dataset: {{name: {channel}_alone, format: frequency, path: sweeps}}\n"
        f"mastercurve: {{T_ref: {T_REF}}}\n"
    )
    targets = ("results/prony/metrics.json", "results/consistency/consistency.json")
    snakemake(workdir, "-j1", *targets, "--configfile", "one.yaml")
    card = json.loads((workdir / targets[0]).read_text())
    assert card["fit_to"] == channel
    assert card[f"frequency_rms_log10_{channel}"] < 0.01  # measured 0.004 (noise 0.002)
    # E'' carries no E_eq: the card says so and has none; |E*| holds E_eq (its low end)
    assert (card["G_eq"] == 0.0) == (channel == "loss")
    checks = json.loads((workdir / targets[1]).read_text())
    assert checks["channels"] == [f"log10_{channel}"]


@pytest.mark.parametrize(
    "channel, stages, refused",
    [
        ("loss", {"strips": True, "membrane": True}, "strips and membrane stages need it"),
        ("loss", {"strips": False, "membrane": True}, "membrane stage needs it"),
        ("loss", {"strips": False, "membrane": False}, None),
        ("complex", {"strips": True, "membrane": True}, None),  # |E*| holds E_eq
    ],
)
def test_loss_alone_is_refused_before_the_first_job_where_a_stage_needs_E_eq(
    tmp_path, channel, stages, refused
):
    """E'' alone gives a card with E_eq = 0 (no rubbery plateau), on which the strips and
    the membrane would not recover: ``validate_inputs`` stops the run with one line naming
    the file and the keys to change, before any job."""
    from smpvisco.analysis.checks.inputs import validate_run_inputs
    from smpvisco.core.errors import InputError

    _one_modulus(tmp_path, channel)
    files = [str(p) for p in sorted(tmp_path.glob("*.csv"))]
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["dataset"].update(format="frequency", path=str(tmp_path), temperature_sweep=None)
    config["evaluation"]["truth"] = None
    config["mastercurve"]["T_ref"] = T_REF
    config["stages"].update(stages)
    if refused is None:
        assert validate_run_inputs(config, files)["n_segments"] == len(files)
        return
    with pytest.raises(InputError, match=refused) as error:
        validate_run_inputs(config, files)
    message = str(error.value)
    assert message.startswith(files[0]) and "\n" not in message
    assert "stages.membrane: false" in message
