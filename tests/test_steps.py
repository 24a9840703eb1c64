"""Tests of smpvisco.identification.steps: each step result survives write -> read, and the
scripts' composition (steps with files between them, both routes compared) gives the card
``chain.identify`` gives in memory, for the staircase, the least-squares and the
frequency-sweep routes."""

from __future__ import annotations

import glob
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.identification.card_choice import CardChoice
from smpvisco.identification.chain import identify
from smpvisco.identification.steps.card import card as card_step
from smpvisco.identification.steps.ingest import ingest as ingest_step
from smpvisco.identification.steps.results import (
    Ingested,
    ShiftedData,
    SpectrumResult,
    SweepResult,
    read_polynomial,
)
from smpvisco.identification.steps.shift import shift as shift_step
from smpvisco.identification.steps.spectrum import spectrum as spectrum_step
from smpvisco.identification.steps.sweep import sweep as sweep_step
from smpvisco.mechanics.material import ViscoelasticMaterial

ROOT = Path(__file__).resolve().parents[1]
SEGMENTS = sorted(glob.glob(str(ROOT / "data/raw/virtual_nafion/relaxation/*.csv")))
SWEEPS = sorted(glob.glob(str(ROOT / "data/raw/virtual_nafion_sweeps/*.csv")))

SHIFT_OUT = ("shift_factors", "shift_fit", "master_curve", "master_frequency", "metrics")
CARD_OUT = ("prony", "table", "rms_vs_n", "metrics")


def _paths(folder: Path, names, suffix=".out") -> dict:
    return {name: folder / f"{name}{suffix}" for name in names}


@pytest.fixture(scope="module")
def config():
    return yaml.safe_load((ROOT / "config.yaml").read_text())


@pytest.fixture(scope="module")
def shipped(config, tmp_path_factory):
    """The ingest and shift steps of the shipped segments, and the spectrum step."""
    ingested = ingest_step(SEGMENTS, config["dataset"], config["ingest"])
    shifted = shift_step(ingested.frame, "segments", config["mastercurve"])
    spectrum = spectrum_step(shifted.master_curve, config["spectrum"], config["prony"]["E_eq_rule"])
    return ingested, shifted, spectrum


def _rewrites_the_same_files(result, paths: dict, folder: Path) -> None:
    """``read(write(x))`` written again gives the same bytes (metrics with NaN included,
    which ``==`` on dicts cannot compare)."""
    folder.mkdir()
    again = {name: folder / Path(path).name for name, path in paths.items()}
    type(result).read(paths).write(again)
    for name, path in paths.items():
        assert Path(path).read_bytes() == again[name].read_bytes(), name


def _frames_equal(a: pd.DataFrame, b: pd.DataFrame) -> None:
    # CSV prints floats with repr (shortest round-trip digits): values come back exactly
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True))


def test_ingest_result_round_trips(shipped, tmp_path):
    ingested = shipped[0]
    paths = _paths(tmp_path, ("segments", "report", "metrics"))
    ingested.write(paths)
    again = Ingested.read(paths)
    _frames_equal(again.frame, ingested.frame)
    assert again.metrics == ingested.metrics
    _rewrites_the_same_files(ingested, paths, tmp_path / "again")
    assert again.metrics["n_segments"] == ingested.frame["segment"].nunique() > 1


def test_shift_result_round_trips_with_its_T_ref(shipped, config, tmp_path):
    shifted = shipped[1]
    paths = _paths(tmp_path, SHIFT_OUT)
    shifted.write(paths)
    again = ShiftedData.read(paths)
    _frames_equal(again.factors, shifted.factors)
    _frames_equal(again.master_curve, shifted.master_curve)
    assert again.master_frequency is None and shifted.master_frequency is None
    assert again.shift_fit == shifted.shift_fit and again.metrics == shifted.metrics
    _rewrites_the_same_files(shifted, paths, tmp_path / "again")
    assert again.T_ref == float(config["mastercurve"]["T_ref"])
    T = np.linspace(100.0, 200.0, 7)
    assert np.array_equal(again.shift_function.log10a(T), shifted.shift_function.log10a(T))


def test_spectrum_result_round_trips(shipped, tmp_path):
    spectrum = shipped[2]
    paths = _paths(tmp_path, ("spectrum", "fit", "metrics"))
    spectrum.write(paths)
    again = SpectrumResult.read(paths)
    assert again.poly.to_dict() == spectrum.poly.to_dict()
    assert again.metrics.keys() == spectrum.metrics.keys()
    _frames_equal(again.table, spectrum.table)
    _rewrites_the_same_files(spectrum, paths, tmp_path / "again")
    assert read_polynomial(paths["fit"]).to_dict() == spectrum.poly.to_dict()


def test_card_and_sweep_results_round_trip(shipped, config, tmp_path):
    _, shifted, spectrum = shipped
    choice = card_step(shifted, spectrum.poly, config)
    paths = _paths(tmp_path, CARD_OUT)
    choice.write(paths)
    again = CardChoice.read(paths)
    assert again.series.to_dict() == choice.series.to_dict()
    assert again.metrics.keys() == choice.metrics.keys()
    _frames_equal(again.rms_curve, choice.rms_curve)
    _rewrites_the_same_files(choice, paths, tmp_path / "again")
    result = sweep_step(choice.series, shifted.factors["temperature_C"], config["dma"])
    sweep_paths = _paths(tmp_path, ("sweep", "metrics"), ".sweep")
    result.write(sweep_paths)
    back = SweepResult.read(sweep_paths)
    _frames_equal(back.frame, result.frame)
    assert back.metrics.keys() == result.metrics.keys()
    _rewrites_the_same_files(result, sweep_paths, tmp_path / "again_sweep")


def _through_files(frame, dataset_format, config, folder: Path) -> CardChoice:
    """The scripts' route: shift -> files -> spectrum -> files -> card with both routes."""
    shift_step(frame, dataset_format, config["mastercurve"]).write(_paths(folder, SHIFT_OUT))
    shifted = ShiftedData.read(_paths(folder, SHIFT_OUT))
    spectrum = spectrum_step(shifted.master_curve, config["spectrum"], config["prony"]["E_eq_rule"])
    spectrum.write(_paths(folder, ("spectrum", "fit", "metrics"), ".spectrum"))
    poly = read_polynomial(folder / "fit.spectrum")
    return card_step(shifted, poly, config)


@pytest.mark.parametrize("least_squares", [False, True], ids=["staircase", "least_squares"])
def test_scripts_route_and_identify_give_the_same_card(shipped, config, tmp_path, least_squares):
    """The card of the files' route (what discretise_prony writes, both routes compared)
    equals identify's (the card's route only), digit for digit; the staircase and the
    least-squares cards differ, so the route switch is seen."""
    config = {
        **config,
        "prony_least_squares": {**config["prony_least_squares"], "card": least_squares},
    }
    frame = shipped[0].frame
    written = _through_files(frame, "segments", config, tmp_path)
    memory = identify(frame, config)
    assert memory.route == written.metrics["route"]
    assert memory.series.to_dict() == written.series.to_dict()
    assert memory.n_terms_grid == written.metrics["n_terms_requested"]
    other = identify(
        frame,
        {
            **config,
            "prony_least_squares": {**config["prony_least_squares"], "card": not least_squares},
        },
    )
    assert other.series.to_dict() != memory.series.to_dict()


@pytest.mark.slow  # the joint shift of 26 sweeps and two least-squares cards: seconds of CPU
def test_scripts_route_and_identify_give_the_same_card_on_sweeps(config, tmp_path):
    config = {
        **config,
        "dataset": {"format": "frequency"},
        "mastercurve": {"T_ref": 160.0, "selected_fit": "best"},
        "prony_least_squares": {**config["prony_least_squares"], "card": True},
    }
    frame = ingest_step(SWEEPS, config["dataset"], {}).frame
    written = _through_files(frame, "frequency", config, tmp_path)
    memory = identify(frame, config, dataset_format="frequency")
    assert memory.master_frequency is not None and len(memory.master_frequency)
    assert "two_process" not in memory.shift.shift_fit  # fitted to relaxation segments only
    assert memory.series.to_dict() == written.series.to_dict()
    assert written.metrics["fitted_to"] == "storage and loss moduli jointly"


def test_material_from_the_card_object_is_the_material_from_its_file(shipped, config):
    series = card_step(shipped[1], shipped[2].poly, config, compare=False).series
    a = ViscoelasticMaterial.from_prony(series)
    b = ViscoelasticMaterial.from_prony(series.to_dict())
    assert a.G_eq == b.G_eq and a.kappa == b.kappa
    assert np.array_equal(a.G, b.G) and np.array_equal(a.tau, b.tau)
    assert a.n_branches == series.tau.size


def test_the_shift_step_carries_the_laws_model_form_record_unless_told_not_to(shipped, config):
    """Every banded identification (the workflow's shift rule, identify, a coverage
    realisation) gets the record its bands read; a bootstrap replicate skips it and is
    otherwise the same shift."""
    from smpvisco.identification.shift.law_crossval import model_form_record
    from smpvisco.identification.shift.time_domain import shift_segments

    frame, shifted = shipped[0].frame, shipped[1]
    record = shifted.shift_fit["model_form"]
    mastercurve = config["mastercurve"]
    # with the factors' covariance: the leave-one-out errors' noise is the chain's
    covariance = shift_segments(frame, **mastercurve).covariance
    again = model_form_record(
        shifted.factors,
        {k: v for k, v in shifted.shift_fit.items() if k != "model_form"},
        shifted.metrics["chain_chi2_reduced"],
        order=int(mastercurve.get("polynomial_order", 3)),
        T_g=mastercurve.get("T_g"),
        covariance=covariance,
    )
    assert record == again
    noise = record["laws"][record["selected"]]["loo_noise_std"]
    std = shifted.factors["log10_aT_std"].to_numpy()
    noise = np.array([np.nan if n is None else n for n in noise])
    judged = np.isfinite(noise)
    assert judged.sum() == len(std) - 1  # every factor but the reference
    # below the std (neighbours share the chain's noise), never far above it
    assert np.all(noise[judged] < 1.5 * std[judged]) and np.mean(noise[judged] / std[judged]) < 1
    assert shifted.metrics["shift_law_model_form_sigma"] == record["selected_model_form_sigma"]
    bare = shift_step(frame, "segments", mastercurve, model_form=False)
    assert "model_form" not in bare.shift_fit and "two_process" not in bare.shift_fit
    assert "shift_law_model_form_sigma" not in bare.metrics
    assert "two_process_weight" not in bare.metrics
    records = ("model_form", "two_process")
    assert bare.shift_fit == {k: v for k, v in shifted.shift_fit.items() if k not in records}
    pd.testing.assert_frame_equal(bare.factors, shifted.factors, check_exact=True)
    assert identify(frame, config).shift.shift_fit["model_form"] == record


def test_the_shift_step_fits_two_processes_to_relaxation_segments(shipped, config):
    """The two-process record is the module's on the same factors and master curve."""
    from smpvisco.identification.shift.two_process import two_process_record

    shifted = shipped[1]
    record = shifted.shift_fit["two_process"]
    base = {k: v for k, v in shifted.shift_fit.items() if k not in ("model_form", "two_process")}
    assert record == two_process_record(shifted.master_curve, shifted.factors, base)
    assert shifted.metrics["two_process_weight"] == record["weight_two"]
    assert shifted.metrics["two_process_delta_aicc"] == record["delta_aicc"]
