"""Sweeps of E' alone (as many literature datasets are): shifted on E', the card fitted to
it, the E'' it implies reported against the E'' the specimen really has."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.identification.formats.sweeps import read_frequency_sweeps
from smpvisco.identification.shift.by_format import shift_by_format
from smpvisco.synthetic import virtual

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = ROOT / "data" / "raw" / "virtual_nafion_sweeps"
NAFION = ROOT / "data" / "reference" / "virtual_nafion.yaml"


@pytest.fixture(scope="module")
def storage_only(tmp_path_factory):
    """The shipped virtual Nafion sweeps with the loss and tan delta columns removed."""
    folder = tmp_path_factory.mktemp("storage_only")
    for path in sorted(SWEEPS.glob("*.csv"))[::2]:  # every other isotherm: 12 degC apart
        lines = path.read_text().splitlines()
        head = [line for line in lines if line.startswith("#")]
        table = pd.read_csv(path, comment="#")
        table = table[["frequency [Hz]", "temperature [degC]", "storage_modulus [MPa]"]]
        (folder / path.name).write_text("\n".join(head) + "\n" + table.to_csv(index=False))
    return read_frequency_sweeps(sorted(folder.glob("*.csv")))


def test_storage_alone_is_read_and_shifted_on_storage(storage_only):
    assert storage_only["loss_MPa"].isna().all()
    out = shift_by_format(storage_only, "frequency", {"T_ref": 160.0, "selected_fit": "best"})
    assert "alone" in out["shift_fit"]["source"]
    spec = virtual.load_truth(NAFION)
    f = out["factors"]
    err = f["log10_aT"] - (spec.shift.log10a(f["temperature_C"]) - spec.shift.log10a(160.0))
    # E' alone carries little of the shift on the glassy plateau, where it is flat (measured:
    # -0.18 at 46 degC with a reported std of 0.18, within 0.045 elsewhere); every factor lies
    # within 3 of its reported standard deviations (0.005 decade floor at T_ref, std 0 there)
    assert np.all(np.abs(err) <= 3.0 * f["log10_aT_std"] + 0.005)
    assert np.max(np.abs(err[f["temperature_C"] > 60.0])) < 0.05
    assert out["master_frequency"]["log10_loss"].isna().all()
    assert np.isfinite(out["master_curve"]["log10_E"]).all()


def test_card_from_storage_alone_implies_the_loss(storage_only):
    import yaml

    from smpvisco.identification.frequency_card import frequency_card
    from smpvisco.identification.prony_fit import least_squares_from_config

    out = shift_by_format(storage_only, "frequency", {"T_ref": 160.0, "selected_fit": "best"})
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    section = {**config["prony_least_squares"], "auto": {"criterion": "discrepancy"}}
    master = out["master_curve"]
    lt, lE = master["log10_t_reduced"].to_numpy(), master["log10_E"].to_numpy()
    from smpvisco.identification.shift.function import ShiftFunction

    lsq = least_squares_from_config(
        lt, lE, ShiftFunction.polynomial([0.0]), 160.0, section={**section, "refine_tau": False},
        prony=config["prony"],
    )  # fmt: skip
    card = frequency_card(lsq, out["master_frequency"], lt, section=section)
    assert card.fit_to == "storage"
    assert card.record()["rms_log10_loss"] is None  # no E'' measured to compare with
    # the E'' the card implies against the specimen's true E'' at the shifted frequencies
    spec = virtual.load_truth(NAFION)
    mf = out["master_frequency"]
    omega = 10.0 ** mf["log10_omega_reduced"].to_numpy()
    _, true_loss = virtual.dynamic_moduli(spec, omega, 160.0)
    x = omega[:, None] * card.fit.tau[None, :]
    implied = (x / (1 + x * x)) @ card.fit.E
    rms = float(np.sqrt(np.mean((np.log10(implied) - np.log10(true_loss)) ** 2)))
    # E'' from E' alone: measured 0.16 decades RMS over the shifted points, most of it at the
    # glassy end, where E'' lies 2-3 decades below E' and the shift is least certain; the bound
    # guards against a card that does not imply the specimen's E'' at all (0.5 decade off)
    assert rms < 0.25
