"""The material card of the configured route, with both routes' numbers and RMS(N).

:func:`card_from_config` runs the paper's staircase (:mod:`smpvisco.identification.staircase`)
and the least-squares route (:mod:`smpvisco.identification.prony_fit`; for frequency inputs
the card fitted to the shifted sweeps, :mod:`smpvisco.identification.frequency_card`) and
returns the card of ``prony_least_squares.card`` with the other route's numbers beside it.
With ``prony_least_squares.smooth`` (``gcv`` | ``lcurve``) the least-squares card is the
smooth one of :mod:`smpvisco.identification.tikhonov` (fitted to the same points: the
master curve, or the shifted sweeps of frequency inputs), the unsmoothed card's RMS and
roughness beside it in the metrics.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.identification.frequency_card import frequency_card
from smpvisco.identification.n_choice import AutoTerms, n_range, rms_versus_n, roughness
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.prony_fit import LeastSquaresProny, least_squares_from_config
from smpvisco.identification.staircase import staircase_by_terms
from smpvisco.identification.tikhonov import smooth_card, tikhonov_relaxation, tikhonov_spectrum

SMOOTH_RULES = ("none", "gcv", "lcurve")
# what a smooth card keeps of the joint frequency route's metrics: which points it is fitted to
_FREQUENCY_KEYS = ("fitted_to", "fit_to", "n_terms_noise_log10")


@dataclass(frozen=True, eq=False)
class CardChoice:
    """The material card of the configured route, its metrics, and both routes' RMS(N)."""

    series: PronySeries
    metrics: dict
    rms_curve: object  # pandas.DataFrame of rms_versus_n (None: not computed)
    negative_moduli: tuple  # staircase NegativeModulus records (empty for least squares)

    def write(self, paths) -> None:
        """``prony`` (the card, prony.json), ``table`` (prony.csv), ``rms_vs_n`` and
        ``metrics`` of ``paths`` (discretise_prony's outputs; attributes or keys)."""
        get = paths.__getitem__ if isinstance(paths, dict) else paths.__getattribute__
        self.series.save_json(get("prony"))
        self.series.to_csv(get("table"))
        atomic_write_csv(get("rms_vs_n"), self.rms_curve)
        atomic_write_json(get("metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> CardChoice:
        """The card, metrics and RMS(N) ``write`` wrote (the negative-moduli records are
        logged by the run, not stored: empty)."""
        get = paths.__getitem__ if isinstance(paths, dict) else paths.__getattribute__
        with open(get("metrics")) as handle:
            metrics = json.load(handle)
        return cls(PronySeries.load_json(get("prony")), metrics, pd.read_csv(get("rms_vs_n")), ())


def card_from_config(
    log10_t,
    log10_E,
    shift,
    T_ref,
    *,
    config: dict,
    poly=None,
    master_frequency=None,
    source="master curve",
) -> CardChoice:
    """The card of ``prony_least_squares.card`` (true: least squares, false: staircase).

    Both routes run; the metrics are those of the card's route, plus the other's RMS
    (``staircase_rms_log10E`` / ``least_squares_*``) and the route name. Beside a
    staircase card the least-squares route runs without tau refinement (a comparison). A
    staircase that is refused (InputError) only stops the run when it is the card.

    Parameters
    ----------
    log10_t, log10_E, shift, T_ref
        The master curve, the selected shift function, the reference temperature (degC).
    config : dict
        With the ``prony``, ``spectrum`` and ``prony_least_squares`` sections.
    poly : LogPolynomial, optional
        The spectrum's log-polynomial fit (refitted when None).
    master_frequency : pandas.DataFrame, optional
        Shifted frequency data (frequency inputs): the least-squares card is then fitted to
        E' and E'' (:func:`smpvisco.identification.frequency_card.frequency_card`).
    source : str
        Names the input in error messages.

    Returns
    -------
    CardChoice
    """

    prony, spectrum = config["prony"], config["spectrum"]
    section = config["prony_least_squares"]

    staircase = staircase_by_terms(
        log10_t, log10_E, shift, T_ref, prony, spectrum, poly=poly, source=source
    )

    # Beside a staircase card the least-squares route is a comparison only: its grid fit
    # (ms) is reported, not the tau refinement (about 1.5 s on the shipped master curve).
    # Frequency inputs: the card is the fit to the sweeps (_joint_route), which takes only
    # the Poisson's ratios, the shift and T_ref of this one, never its refined times.
    frequency = master_frequency is not None and len(master_frequency) > 0
    refined = section["card"] and not frequency
    compare_only = section if refined else {**section, "refine_tau": False}
    lsq = least_squares_from_config(
        log10_t, log10_E, shift, T_ref, section=compare_only, prony=prony, source=source, poly=poly
    )
    lsq_metrics = lsq.metrics(log10_t, log10_E)
    try:
        stair = staircase(prony["n_terms"])
    except InputError:
        if not section["card"]:
            raise
        stair = None
    auto = AutoTerms.from_mapping(section.get("auto"))
    curve = rms_versus_n(
        log10_t,
        log10_E,
        n_range(log10_t, auto.max_per_decade, auto.n_min),
        staircase=lambda n: staircase(n).series,
        margin_decades=float(prony.get("margin_decades", 0.0)),
        E_eq=lsq.series.E_eq if section.get("E_eq", "rule") == "rule" else None,
        # the N choice's grid fits, the same fits (grids, E_eq): not made twice
        known=dict(lsq.rms_curve) if lsq.criterion is not None else None,
    )
    master = (log10_t, log10_E)
    lsq, lsq_metrics = _finished_least_squares(
        lsq, lsq_metrics, master, curve, section=section, prony=prony,
        master_frequency=master_frequency if frequency else None,
    )  # fmt: skip
    route = prony.get("spectrum_route", "schwarzl_staverman")
    return _chosen(section["card"], lsq, lsq_metrics, stair, master, curve, spectrum_route=route)


def _finished_least_squares(lsq, lsq_metrics, master, curve, *, section, prony, master_frequency):
    """The least-squares card as the config finishes it: refitted to E' and E'' for
    frequency inputs (:func:`_joint_route`), its roughness, and the smooth card in its
    place when ``smooth`` is set (:func:`_smooth_route`)."""
    if master_frequency is not None:
        lsq, lsq_metrics = _joint_route(lsq, master_frequency, master, curve, section, prony)
    lsq_metrics["card_roughness_log10"] = roughness(lsq.series.G)
    if section.get("smooth", "none") != "none":
        lsq, lsq_metrics = _smooth_route(lsq, lsq_metrics, master, master_frequency, section, prony)
    return lsq, lsq_metrics


def _chosen(
    least_squares_card, lsq, lsq_metrics, stair, master, curve, *, spectrum_route
) -> CardChoice:
    """The card of the configured route with both routes' numbers in its metrics, and
    ``card_spectrum``: the spectrum the card's moduli come from (``none`` for least squares);
    a gate on a spectrum route applies only to the route the card is built on
    (tests/tolerances.yaml, not_applicable_when)."""
    if least_squares_card:
        metrics = dict(lsq_metrics)
        metrics["staircase_rms_log10E"] = (
            None if stair is None else stair.metrics(*master)["prony_rms_log10E"]
        )
        series, negatives = lsq.series, ()
    else:
        metrics = stair.metrics(*master)
        metrics["route"] = "staircase"
        series, negatives = stair.series, stair.negative_moduli
    metrics["card_spectrum"] = "none" if least_squares_card else spectrum_route
    for key in ("prony_rms_log10E", "prony_max_log10E", "n_terms", "n_terms_requested"):
        metrics[f"least_squares_{key.removeprefix('prony_')}"] = lsq_metrics[key]
    return CardChoice(series, metrics, curve, tuple(negatives))


def _joint_route(lsq, master_frequency, master, curve, section, prony):
    """The least-squares result replaced by the joint E'/E'' fit (frequency inputs); its
    RMS(N) goes into ``curve``."""
    log10_t, log10_E = master
    card = frequency_card(
        lsq,
        master_frequency,
        log10_t,
        section=section,
        margin_decades=float(prony.get("margin_decades", 0.0)),
    )
    series, joint, n_joint = card.series, card.rms_curve, card.n_terms
    lsq = LeastSquaresProny(series, n_joint, False, tuple(joint), lsq.criterion, False)
    joint_rms = dict(joint)
    curve["rms_log10_joint_storage_loss"] = [joint_rms.get(n, np.nan) for n in curve.n_terms]
    metrics = lsq.metrics(log10_t, log10_E)
    record = card.record()
    metrics["fitted_to"] = {
        "both": "storage and loss moduli jointly",
        "storage": "storage modulus alone (loss modulus implied)",
        "loss": "loss modulus alone (storage modulus implied, E_eq from it)",
        "complex": "complex modulus |E*| alone (storage and loss moduli implied)",
    }[record["fit_to"]]
    if record["fit_to"] == "loss" and not np.all(np.isfinite(master_frequency["log10_storage"])):
        metrics["fitted_to"] = (
            "loss modulus alone (storage modulus implied, E_eq = 0: not measured)"
        )
    metrics["fit_to"] = record["fit_to"]
    metrics["frequency_rms_log10_storage"] = record["rms_log10_storage"]
    metrics["frequency_rms_log10_loss"] = record["rms_log10_loss"]
    metrics["frequency_rms_log10_complex"] = record["rms_log10_complex"]
    metrics["n_terms_noise_log10"] = record["noise_log10"]
    metrics["n_terms_reached_noise"] = record["reached_noise"]
    metrics["roughness_log10"] = record["roughness_log10"]
    return lsq, metrics


def _smooth_route(lsq, lsq_metrics, master, master_frequency, section, prony):
    """The least-squares result replaced by the smooth (Tikhonov) card on the same points;
    the unsmoothed card's RMS on the master curve and roughness stay in the metrics."""
    rule = section["smooth"]
    if rule not in SMOOTH_RULES:
        raise InputError("prony_least_squares", f"unknown smooth rule {rule!r}", "smooth")
    per_decade = float(section.get("smooth_terms_per_decade", 5.0))
    s = lsq.series
    if master_frequency is not None:
        fit_to = lsq_metrics.get("fit_to", "both")
        spec = tikhonov_spectrum(
            master_frequency["log10_omega_reduced"].to_numpy(float),
            master_frequency["log10_storage"].to_numpy(float),
            master_frequency["log10_loss"].to_numpy(float),
            channels=("storage", "loss") if fit_to == "both" else (fit_to,),
            per_decade=per_decade,
            rule=rule,
        )
    else:
        spec = tikhonov_relaxation(
            *master,
            per_decade=per_decade,
            rule=rule,
            margin_decades=float(prony.get("margin_decades", 0.0)),
            E_eq=s.E_eq if lsq.E_eq_fixed else None,
        )
    series = smooth_card(spec, shift=s.shift, T_ref=s.T_ref, nu_rubbery=s.nu_r, nu_glassy=s.nu_g)
    smooth = LeastSquaresProny(
        series, int(spec.tau.size), False, lsq.rms_curve, lsq.criterion, lsq.E_eq_fixed
    )
    carried = {k: v for k, v in lsq_metrics.items() if k in _FREQUENCY_KEYS}
    metrics = {**smooth.metrics(*master), **carried}
    metrics.update(
        {
            "card_roughness_log10": roughness(series.G),
            "smooth": rule,
            "smooth_lambda": spec.lam,
            "smooth_rms_log10_fitted": spec.rms_log10,
            "unsmoothed_n_terms": lsq_metrics["n_terms"],
            "unsmoothed_rms_log10E": lsq_metrics["prony_rms_log10E"],
            "unsmoothed_card_roughness_log10": lsq_metrics["card_roughness_log10"],
        }
    )
    return smooth, metrics
