"""The N study (smpvisco.analysis.studies.n_study) against the route of the workflow's own jobs:
the card of discretise_prony run by simulate_protocol."""

import numpy as np
import pandas as pd
import pytest

from smpvisco.analysis.claims.recovery import recovery_metrics
from smpvisco.analysis.studies.n_study import StaircaseInputs, StudyRuns, n_study
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.staircase import prony_from_config
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import build_protocol
from smpvisco.mechanics.uniaxial import StepControl, run_protocol

SHIFT = ShiftFunction.polynomial((2.76e-6, -4.78e-4, -0.171, 28.2))  # test input only
PRONY = {
    "n_terms": 12,
    "spectrum_route": "schwarzl_staverman",
    "E_eq_rule": "min_measured",
    "E_glassy_rule": "polynomial_at_tmin",
    "nu_rubbery": 0.5,
    "nu_glassy": 0.35,
    "margin_decades": 0.0,
    "on_negative": "merge",
    "negative_tolerance": 0.05,
}
SPECTRUM = {
    "polynomial_order": 7,
    "grid_points_per_decade": 20,
    "ss_method": "paper",
    "nnls_points_per_decade": 2,
}
METRICS = {"unload_segment": "unload", "levels": [0.1, 0.5, 0.9], "rate_smoothing_C": 3.0}
SPEC = {
    "initial_temperature_C": 120.0,
    "segments": [
        {"name": "stretch", "kind": "strain_ramp", "strain_target": 0.3, "duration_s": 72.0},
        {"name": "cool", "kind": "temperature_ramp", "control": "strain",
         "temperature_target_C": 40.0, "rate_C_per_min": 3.0},
        {"name": "unload", "kind": "release", "duration_s": 60.0},
        {"name": "recover", "kind": "temperature_ramp", "control": "force",
         "temperature_target_C": 160.0, "rate_C_per_min": 1.0},
    ],
}  # fmt: skip


def master_curve():
    """A smooth Nafion-like relaxation modulus over 14 decades of reduced time."""
    log_tau = np.linspace(4.0, -16.0, 81)
    weights = np.exp(-0.5 * ((log_tau + 8.0) / 3.0) ** 2)
    E = 600.0 * weights / weights.sum()
    log10_t = np.linspace(-12.0, 2.0, 141)
    t = 10.0**log10_t
    modulus = 0.25 + (E[:, None] * np.exp(-t[None, :] / 10.0 ** log_tau[:, None])).sum(axis=0)
    return log10_t, np.log10(modulus)


@pytest.fixture(scope="module")
def study():
    log10_t, log10_E = master_curve()
    identification = StaircaseInputs(
        log10_t=log10_t,
        log10_E=log10_E,
        shift=SHIFT,
        poly=None,
        T_ref=160.0,
        prony=PRONY,
        spectrum=SPECTRUM,
    )
    runs = StudyRuns(
        protocols={"sme": build_protocol("sme", SPEC)},
        cases=["sme"],
        control=StepControl(step_factor=2.0),
        metrics=METRICS,
    )
    # the workflow's route: the card as discretise_prony writes it, run as simulate_protocol
    card = prony_from_config(log10_t, log10_E, SHIFT, 160.0, PRONY, SPECTRUM).series.to_dict()
    direct = run_protocol(
        ViscoelasticMaterial.from_prony(card), SHIFT, runs.protocols["sme"], runs.control
    ).frame
    table, label = n_study(
        identification,
        runs,
        [4, PRONY["n_terms"]],
        references={"sme": direct},
        reference_label="direct",
    )
    return table.set_index("n_terms_requested"), label, card, direct


def test_the_card_own_n_reproduces_the_card_run_exactly(study):
    table, label, card, direct = study
    row = table.loc[PRONY["n_terms"]]
    assert label == "direct" and row["n_terms"] == len(card["tau"])
    # same inputs, same deterministic code path: bit-identical histories, so gaps are 0
    assert row["max_abs_strain_difference"] == 0.0
    assert row["delta_T_recovery_50_C"] == 0.0
    assert row["T_recovery_50_C"] == recovery_metrics(direct)["T_recovery_50_C"]


def test_fewer_terms_fit_worse_and_move_the_recovery(study):
    table = study[0]
    coarse, card_n = table.loc[4], table.loc[PRONY["n_terms"]]
    assert coarse["n_terms"] <= 4
    assert coarse["prony_rms_log10E"] > card_n["prony_rms_log10E"]
    assert coarse["max_abs_strain_difference"] > 0.05  # 4 terms over 14 decades (measured 0.16)


def test_without_references_the_finest_n_is_the_reference(study):
    table, _, card, direct = study
    log10_t, log10_E = master_curve()
    identification = StaircaseInputs(log10_t, log10_E, SHIFT, None, 160.0, PRONY, SPECTRUM)
    runs = StudyRuns(
        {"sme": build_protocol("sme", SPEC)}, ["sme"], StepControl(step_factor=2.0), METRICS
    )
    alone, label = n_study(identification, runs, [PRONY["n_terms"]])
    assert label.startswith("finest N = 12")
    assert alone["max_abs_strain_difference"].iloc[0] == 0.0
    pd.testing.assert_series_equal(
        alone.iloc[0][["T_recovery_10_C", "T_recovery_90_C"]],
        table.loc[PRONY["n_terms"]][["T_recovery_10_C", "T_recovery_90_C"]],
        check_names=False,
    )
