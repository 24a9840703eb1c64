"""Tests of the report's uncertainty section (the paper-inside-the-band verdict and rows),
of the band columns of the claims table, and of the bands in Figs. 1-6."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402
from helpers.workflow import CI_CONFIG, REPO, dry_run_jobs, make_workdir  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402

from smpvisco.analysis.claims.recovery import heating_curve  # noqa: E402
from smpvisco.identification.prony import PronySeries  # noqa: E402
from smpvisco.identification.shift.function import ShiftFunction  # noqa: E402
from smpvisco.reporting import plotting, recovery_plots  # noqa: E402
from smpvisco.reporting import uncertainty_section as us  # noqa: E402
from smpvisco.reporting.report import build_report  # noqa: E402
from smpvisco.reporting.report_inputs import ReportInputs  # noqa: E402

ENTRY = {"median": 1.0, "lo_95": 0.9, "hi_95": 1.1, "total_lo_95": 0.8, "total_hi_95": 1.2}


def test_paper_value_inside_and_outside_the_band():
    assert us.paper_in_band(1.15, ENTRY) == us.INSIDE  # inside the total band only
    assert us.paper_in_band(1.15, ENTRY, prefix="").startswith(us.OUTSIDE)
    verdict = us.paper_in_band(0.5, ENTRY)
    assert verdict.startswith(us.OUTSIDE) and "0.3" in verdict  # 0.8 - 0.5
    assert us.paper_in_band(None, ENTRY) == ""
    assert us.paper_in_band(1.0, {"median": 1.0, "lo_95": float("nan"), "hi_95": 1.0}) == (
        "not computed"
    )


def test_scalar_rows_judge_the_configured_paper_values():
    metrics = {
        "G_eq": {**ENTRY, "lo_90": 0.95, "hi_90": 1.05},
        "transition_onset_C": {"median": 55.0, "lo_95": 54.0, "hi_95": 56.0},
    }
    rows = {
        r["quantity"]: r
        for r in us.scalar_rows(metrics, {"G_eq": 1.0, "transition_span_C": [50.0, 140.0]})
    }
    assert rows["G_eq [MPa]"]["verdict"] == us.INSIDE
    assert rows["transition onset [degC]"]["verdict"].startswith(us.OUTSIDE)
    assert rows["G_eq [MPa]"]["90 % (noise)"] == "0.95 .. 1.05"
    # without a paper section nothing is judged
    assert all(r["verdict"] == "" for r in us.scalar_rows(metrics, None))


def test_strip_rows_judge_separation_and_merge():
    metrics = {
        "n_replicates": 4,
        "separation_C": {
            "median": 40.0,
            "lo_90": 40.0,
            "hi_90": 40.0,
            "lo_95": 40.0,
            "hi_95": 40.0,
        },
        "tme_85_T_recovery_10_C": {"median": 56.0, "lo_90": 55.5, "hi_90": 56.5},
    }
    rows = {r["quantity"]: r for r in us.strip_rows(metrics, {"dual_separation_C": 80.0})}
    assert rows["separation_C"]["verdict"].startswith(us.OUTSIDE)
    assert rows["tme_85_T_recovery_10_C"]["verdict"] == ""
    assert "n_replicates" not in rows


# --- the section says the run's noise model and references --------------------------------

FREQUENCY = {
    "data": "frequency sweeps: log10 E', log10 E'' + per-sweep, per-channel sigma z "
    "(residual of the smooth polynomial), E'/E'' correlated as measured",
    "correlation": 0.0142,
}
MASTER = {
    "data": "given master curve (time domain): + sigma z per point, sigma from the "
    "residuals of the local cubic through the neighbours",
    "shift": "given shift factors drawn with their log10_aT_std",
}
LS_REFERENCES = {
    "card_route": "least_squares",
    "discretisation_reference": "least-squares card on 68 grid terms (4 x 17), tau not refined",
    "model_form_reference": "none: no independent route fits the data better",
}


def test_the_section_names_the_noise_model_of_each_input_format():
    # raw segments (and long tables): no replicate_model in bands.json
    assert "force-resolution part per file" in us.noise_model_text(None)
    sweeps = us.noise_model_text(FREQUENCY)
    assert "frequency sweeps" in sweeps and "correlated" in sweeps and "0.0142" in sweeps
    assert "sigma_f" not in sweeps
    master = us.noise_model_text(MASTER)
    assert "given master curve" in master and "drawn with their log10_aT_std" in master
    held = us.noise_model_text({**MASTER, "shift": "none given: a(T) = 1 held fixed"})
    assert "a(T) = 1 held fixed" in held


def test_the_section_names_the_references_of_the_total_band():
    staircase = us.references_text(None, 112)
    assert "staircase" in staircase and "least-squares card" in staircase
    assert "112 terms" in staircase and "larger of two" in staircase
    ls = us.references_text(LS_REFERENCES)
    assert "discretisation error alone" in ls and "68 grid terms" in ls
    assert "no model-form reference" in ls and "larger of" not in ls
    html_text = us.uncertainty_section(
        {"n_replicates": 4},
        {"n_replicates": 2, "tme_155_T_recovery_10_C": {"median": 1.0}},
        {},
        None,
        notes={"replicate_model": FREQUENCY, "references": LS_REFERENCES},
    )
    assert "frequency sweeps" in html_text and "discretisation error alone" in html_text
    assert "sigma_f" not in html_text and us.TOTAL in html_text
    assert "2 replicate cards" in html_text
    # a staircase on raw segments, as bands.json of the default run says (nothing)
    default = us.uncertainty_section({"n_replicates": 50}, {}, {}, None)
    assert "force-resolution part per file" in default and "larger of two" in default


def test_modelling_choices_show_the_settings_of_the_card_route():
    from smpvisco.reporting.choices_section import modelling_choices

    config = yaml.safe_load(open(REPO / "config.yaml"))
    config.pop("membrane")  # its rows need the schema's defaults, and are not at issue
    topics = {r["topic"]: r for r in modelling_choices(config)}
    assert "source of H for the staircase" in topics and "material card" not in topics
    assert topics["number of terms N"]["where"].endswith("prony.n_terms")
    config["prony_least_squares"] = {**config["prony_least_squares"], "card": True}
    topics = {r["topic"]: r for r in modelling_choices(config)}
    assert "least squares" in topics["material card"]["choice"]
    assert not {"source of H for the staircase", "negative staircase terms"} & set(topics)
    n_terms = topics["number of terms N"]
    assert n_terms["where"].endswith("prony_least_squares.n_terms")
    assert "RMS log10 E <= 0.004" in n_terms["choice"]
    assert "freed" in topics["relaxation times"]["choice"]


# --- the claims table carries the bands ---------------------------------------------------


def _report(metrics):
    config = yaml.safe_load(open(REPO / "config.yaml"))
    return build_report(ReportInputs(config=config, metrics=metrics))


def _claims_table(text: str) -> str:
    start = text.index(">Claims of the paper, one by one</h2>")
    return text[start : text.index("</table>", start)]


def test_the_claim_table_has_the_band_and_its_verdict_beside_the_claims_verdict():
    prony = {"G_eq": 0.0876, "kappa": 735.0}
    bands = {
        "n_replicates": 5,
        # the paper's G_eq = 0.087 lies inside; its kappa = 744.4 lies 4.4 above
        "G_eq": {
            "median": 0.0876,
            "lo_90": 0.0872,
            "hi_90": 0.0878,
            "total_lo_95": 0.0869,
            "total_hi_95": 0.0881,
            "total_lo_90": 0.0870,
            "total_hi_90": 0.0880,
        },
        "kappa": {"median": 735.0, "lo_95": 730.0, "hi_95": 740.0, "lo_90": 731.0, "hi_90": 739.0},
    }
    table = _claims_table(_report({"prony": prony, "uncertainty": bands}))
    assert us.BAND_COLUMN in table and us.BAND_VERDICT_COLUMN in table
    assert ">verdict<" in table  # the claim's own verdict stays
    assert "G_eq [MPa]: inside" in table
    assert "kappa [MPa]: paper 4.4 above the band" in table
    assert "730 .. 740 (noise)" in table and "0.087 .. 0.088 / 0.0869 .. 0.0881 (total)" in table
    # claim 2 has no band, and says so
    assert "no band" in table
    # without bands the table is as before
    assert us.BAND_COLUMN not in _claims_table(_report({"prony": prony}))


def test_the_claim_bands_artifact_carries_each_interval_and_verdict():
    config = yaml.safe_load(open(REPO / "config.yaml"))
    assert us.claim_band_metrics({"prony": {}}, config) == {"bands": False}
    kappa = {"median": 735.0, "lo_95": 730.0, "hi_95": 740.0, "lo_90": 731.0, "hi_90": 739.0}
    out = us.claim_band_metrics({"uncertainty": {"kappa": kappa}}, config)
    entry = next(v for v in out.values() if isinstance(v, dict) and v["quantity"] == "kappa [MPa]")
    assert (entry["lo_90"], entry["hi_95"], entry["band"]) == (731.0, 740.0, "noise")
    assert entry["inside"] is False and entry["distance"] == pytest.approx(4.4)  # 744.4 - 740


# --- the figures get the bands when the uncertainty stage runs ----------------------------


@pytest.mark.slow  # three dry runs of the workflow: about 20 s of CPU
@pytest.mark.workflow  # starts Snakemake
def test_figures_take_the_bands_only_when_the_uncertainty_stage_runs(tmp_path):
    workdir = make_workdir(tmp_path / "run")
    off = tmp_path / "off.yaml"
    off.write_text("stages:\n  uncertainty: false\n")
    fig1 = dry_run_jobs(workdir, "fig1", "--configfile", CI_CONFIG)
    assert {"plot_fig1", "uncertainty_bands", "bootstrap_identification"} <= set(fig1), fig1
    assert "strip_bands" not in fig1
    fig4 = dry_run_jobs(workdir, "fig4", "--configfile", CI_CONFIG)
    assert {"plot_fig4", "strip_bands", "simulate_replicate_strips"} <= set(fig4), fig4
    jobs = dry_run_jobs(
        workdir, "fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "--configfile", CI_CONFIG, str(off)
    )
    assert {f"plot_fig{n}" for n in range(1, 7)} <= set(jobs), jobs
    assert not {"uncertainty_bands", "strip_bands", "bootstrap_identification"} & set(jobs)


# --- the figures draw the bands -----------------------------------------------------------


def _polygons(ax):
    return [c for c in ax.collections if isinstance(c, PolyCollection)]


def _y_span(collection):
    y = np.concatenate([p.vertices[:, 1] for p in collection.get_paths()])
    return y.min(), y.max()


def _entry(median, half):
    median = np.asarray(median, dtype=float)
    return {
        "median": median.tolist(),
        **{
            f"{s}_{p}": (median + sign * half).tolist()
            for p in (90, 95)
            for s, sign in (("lo", -1), ("hi", 1))
        },
        **{
            f"total_{s}_{p}": (median + 3 * sign * half).tolist()
            for p in (90, 95)
            for s, sign in (("lo", -1), ("hi", 1))
        },
    }


SHIFT = ShiftFunction.polynomial([-0.17, 27.2])  # log10 a = 0 at 160 degC


def _card():
    tau = np.logspace(4, -4, 9)
    E = np.full(9, 50.0)
    return PronySeries(160.0, SHIFT, tau, E, E / 3, 1.0, 1 / 3, 451.0, 450.0, 700.0, 0.5, 0.35)


def _identification_bands():
    log10_t, T = np.linspace(-4, 4, 21), np.linspace(40.0, 180.0, 15)
    card = _card()
    storage = 10.0 ** np.linspace(2.6, 0.3, T.size)
    return {
        "n_replicates": 5,
        "levels": [0.9, 0.95],
        "grid": {"log10_t": log10_t.tolist(), "temperatures_C": T.tolist(), "cell_average": True},
        "log10_E": _entry(np.log10(card.relaxation_modulus(10.0**log10_t)), 0.001),
        "log10_aT": _entry(SHIFT.log10a(T), 0.01),
        "log10_aT_fit": _entry(SHIFT.log10a(T), 0.005),
        "temperature_C": T.tolist(),
        "storage_MPa": _entry(storage, 0.02 * storage),
        "tan_delta": _entry(np.full(T.size, 0.2), 0.01),
        "E": _entry(card.E, 5.0),
    }


def test_figures_1_to_3_draw_the_identification_bands():
    bands, card = _identification_bands(), _card()
    T = np.asarray(bands["temperature_C"])
    master = pd.DataFrame(
        {
            "segment": np.repeat(["a", "b"], 5),
            "temperature_C": np.repeat([80.0, 120.0], 5),
            "log10_t_reduced": np.linspace(-3, 3, 10),
        }
    )
    master["log10_E"] = np.log10(card.relaxation_modulus(10.0 ** master["log10_t_reduced"]))
    fig = plotting.fig1_master_curve(master, card, bands=bands)
    below = next(ax for ax in fig.axes if ax.get_ylabel() == "minus card [decades]")
    total, noise = _polygons(below)
    # about the card: the total band spans +-3 x 0.001 decades, the noise band +-0.001
    assert np.allclose(_y_span(total), (-0.003, 0.003)) and np.allclose(
        _y_span(noise), (-1e-3, 1e-3)
    )
    # each term's noise interval, on G_i = E_i / 3 of this card: 50 -+ 5 MPa -> 15 .. 18.3
    (terms,) = [c for c in fig.axes[1].collections if isinstance(c, LineCollection)]
    assert np.allclose(np.concatenate(terms.get_segments())[:, 1].min(), 15.0)
    assert np.allclose(np.concatenate(terms.get_segments())[:, 1].max(), 55.0 / 3)
    assert not any(_polygons(ax) for ax in plotting.fig1_master_curve(master, card).axes)
    factors = pd.DataFrame({"temperature_C": T, "log10_aT": SHIFT.log10a(T), "log10_aT_std": 0.01})
    fig = plotting.fig2_shift_factors(
        factors, {"polynomial": SHIFT}, T_ref=160.0, bands=bands, selected=("polynomial", SHIFT)
    )
    (fit_band,) = _polygons(fig.axes[1])
    assert np.allclose(_y_span(fit_band), (-0.015, 0.015))  # the total band: 3 x 0.005
    sweep = pd.DataFrame(
        {
            "temperature_C": T,
            "storage_MPa": bands["storage_MPa"]["median"],
            "tan_delta": bands["tan_delta"]["median"],
        }
    )
    fig = plotting.fig3_dma_sweep(sweep, frequency_hz=1.0, bands=bands)
    assert all(len(_polygons(ax)) == 2 for ax in fig.axes)
    plt.close("all")


def _history(T_half, *, holds=False):
    """A strip history: programming, unloading at 40 degC, a heating ramp (or ramps and
    holds) in which the strain of 0.3 recovers around ``T_half``."""
    T = np.linspace(41.0, 181.0, 141)
    strain = 0.15 * (1.0 - np.tanh((T - T_half) / 8.0))
    kinds = np.where((np.arange(T.size) // 20) % 2 == 1, "hold", "temperature_ramp")
    return pd.DataFrame(
        {
            "time_s": np.arange(T.size + 2) * 60.0,
            "temperature_C": [T_half, 40.0, *T],
            "strain": [0.3, 0.3, *strain],
            "segment": [
                "program",
                "unload",
                *(f"stage_{i // 20}" if holds else "recover" for i in range(T.size)),
            ],
            "segment_kind": [
                "strain_ramp",
                "release",
                *(kinds if holds else ["temperature_ramp"] * T.size),
            ],
        }
    )


def _strip_entry(T_half):
    curve = heating_curve(_history(T_half), "recover")
    x = curve["temperature_C"].to_numpy()
    return {
        "curve_x": x.tolist(),
        "curve_x_name": "temperature_C",
        "curve_strain": _entry(curve["strain"].to_numpy(), 0.01),
        "T_recovery_10_C": _entry([T_half - 10.0], 0.5),
        "T_recovery_50_C": _entry([T_half], 0.5),
    }


def test_figures_4_to_6_draw_the_strip_bands():
    cases = {"tme_155": 155.0, "tme_85": 85.0}
    bands = {
        "n_replicates": 4,
        "levels": [0.9, 0.95],
        "cases": {c: _strip_entry(Td - 30.0) for c, Td in cases.items()},
        "separation_C": _entry([80.0], 2.0),
        "merge_C": _entry([130.0], 2.0),
    }
    model = {c: _history(Td - 30.0) for c in cases for Td in [cases[c]]}
    distributions = {c: (np.logspace(3, -3, 7), np.ones(7)) for c in cases}
    spectrum = (np.logspace(3, -3, 7), np.ones(7))
    fig = recovery_plots.fig4_temperature_memory(
        model, None, cases, distributions, None, spectrum, bands=bands
    )
    drawn = [p for p in _polygons(fig.axes[0]) if p.get_paths()]
    # one band per case, in percent strain: 100 x (curve -+ 3 x 0.01), total band
    assert len(drawn) == 2
    strain = 100 * heating_curve(_history(125.0), "recover")["strain"]
    assert np.allclose(_y_span(drawn[0]), (strain.min() - 3.0, strain.max() + 3.0))
    legend = " ".join(t.get_text() for t in fig.axes[0].get_legend().texts)
    assert "T at 10/50/90 % recovery: 90 % interval (widest 3 °C)" in legend  # 2 x 3 x 0.5
    pairs = {"tme_155": (155.0, 85.0), "tme_85": (120.0, 85.0)}
    fig = recovery_plots.fig6_dual_programming(
        model,
        None,
        pairs,
        separation_pair=list(cases),
        merge_pair=list(cases),
        threshold=0.01,
        bands=bands,
    )
    assert [p for p in _polygons(fig.axes[0]) if p.get_paths()]
    legend = " ".join(t.get_text() for t in fig.axes[1].get_legend().texts)
    assert "separation: 90 % interval 74.0-86.0" in legend  # total band: 80 -+ 3 x 2
    multi = {"multi_stage": {**_strip_entry(100.0), "curve_x_name": "time_s"}}
    fig = recovery_plots.fig5_multi_stage(
        _history(100.0, holds=True),
        unload_segment="unload",
        bands={**bands, "cases": multi},
        case="multi_stage",
    )
    assert [p for p in _polygons(fig.axes[0]) if p.get_paths()]
    plt.close("all")


def test_figures_say_when_the_total_band_has_no_model_form_reference():
    """A least-squares card's bands carry ``model_form_error: None``: the legends of
    Figs. 1 and 4 name its total band noise + discretisation, not noise + card error."""
    from smpvisco.reporting.uncertainty_plots import BAND_NAMES, NO_MODEL_FORM

    cases = {"tme_155": 155.0}

    def legend_of_fig4(model_form_error):
        entry = _strip_entry(125.0)
        entry["curve_strain"]["model_form_error"] = model_form_error
        bands = {"n_replicates": 4, "levels": [0.9, 0.95], "cases": {"tme_155": entry}}
        spectrum = (np.logspace(3, -3, 7), np.ones(7))
        fig = recovery_plots.fig4_temperature_memory(
            {"tme_155": _history(125.0)},
            None,
            cases,
            {"tme_155": spectrum},
            None,
            spectrum,
            bands=bands,
        )
        return " ".join(t.get_text() for t in fig.axes[0].get_legend().texts)

    assert NO_MODEL_FORM in legend_of_fig4(None)
    staircase = legend_of_fig4([0.01] * 141)
    assert BAND_NAMES["total"] in staircase and NO_MODEL_FORM not in staircase
    bands, card = _identification_bands(), _card()
    bands["log10_E"]["model_form_error"] = None
    master = pd.DataFrame(
        {
            "segment": ["a"] * 5,
            "temperature_C": [80.0] * 5,
            "log10_t_reduced": np.linspace(-3, 3, 5),
        }
    )
    master["log10_E"] = np.log10(card.relaxation_modulus(10.0 ** master["log10_t_reduced"]))
    fig = plotting.fig1_master_curve(master, card, bands=bands)
    below = next(ax for ax in fig.axes if ax.get_ylabel() == "minus card [decades]")
    assert NO_MODEL_FORM in " ".join(t.get_text() for t in below.get_legend().texts)
    plt.close("all")


def test_tm_map_draws_total_and_noise_bands_about_the_card():
    from smpvisco.reporting.uncertainty_plots import fig_tm_map

    x = np.array([60.0, 90.0, 120.0])
    columns = {"programming_C": x, "heating_rate_C_per_min": [1.0] * 3}
    for key in ("T_recovery_10_C", "T_recovery_50_C", "T_recovery_90_C"):
        columns |= {
            key: x - 10,
            f"{key}_lo_90": x - 10.1,
            f"{key}_hi_90": x - 9.9,
            f"{key}_total_lo_90": x - 11,
            f"{key}_total_hi_90": x - 9,
        }
    fig = fig_tm_map([pd.DataFrame(columns)])
    top, bottom = fig.axes[:3], fig.axes[3:]
    assert len(fig.axes) == 6 and "light: total" in fig._suptitle.get_text()
    # each lower panel: the total band (+-1 about the card) and the noise band (+-0.1)
    for ax in bottom:
        spans = [np.ptp(c.get_paths()[0].vertices[:, 1]) for c in ax.collections]
        assert spans == pytest.approx([2.0, 0.2])
    assert all(not ax.collections for ax in top)
    noise_only = pd.DataFrame({k: v for k, v in columns.items() if "total" not in k})
    assert "light: total" not in fig_tm_map([noise_only])._suptitle.get_text()
    plt.close("all")
