"""The paper's DMA numbers (claims 1-3) of a virtual specimen, as the workflow measures them.

The paper identifies its Nafion from DMA: G_eq and kappa (claim 1), a Prony card whose G_i
span about 3 decades over about 1e24 s of tau (claim 2) and a tan d transition from 50 to
140 degC at 1 Hz (claim 3). :func:`measure` reads these numbers off a candidate truth the
way the workflow reads them off the shipped specimen, without noise: the exact virtual
segments of its protocol (``virtual.noise_free_segments``), ingested
(``ingest.prepare_segments`` with the config's ``ingest`` section), identified
(``chain.identify``: shift, polynomial, the configured card), the card's metrics
(``prony.card_metrics``) and its 1 Hz sweep by eq. 11 read with the report's own transition
rule (``dma.transition_metrics`` with ``dma.transition_fraction`` and ``dma.min_prominence``,
on the cell-averaged sweep when ``dma.cell_average``, as ``scripts/predict_dma_sweep.py``
does). :func:`residuals` divides each gap to the paper by the band inside which the report
calls that claim reproduced (5 % for G_eq and kappa, 0.5 decade of G_i span, 2 decades of
tau span, 5 degC for onset and end; ``smpvisco.analysis.claims.verdicts``), so one unit means the
same for every number.

What it reads of the config: ``ingest``, ``mastercurve``, ``spectrum``, ``prony``,
``prony_least_squares``, ``dma`` and of ``paper`` only ``G_eq``, ``kappa``,
``transition_span_C`` and ``shift_polynomial`` (:func:`dma_inputs`). The strip and membrane
protocols and the paper's claims 4-8 are never read, so they can be predictions.

Coordinates of a truth (``x``, :func:`to_coordinates`): log10 E_inf, log10 E_neq_total, then
per process its centre (log10 tau) and log10 width, then for K processes K - 1 log-ratios
of the weights to the first one (weights = softmax, so they stay positive and add up to 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from smpvisco.identification import dma
from smpvisco.identification.chain import identify
from smpvisco.identification.dma import temperature_range
from smpvisco.identification.formats.segments import RawSegment
from smpvisco.identification.prony import card_metrics
from smpvisco.identification.segments import prepare_segments
from smpvisco.synthetic import truth_file, virtual

# Claim 2 (paper Sec. 3.2): "G_i span about 3 decades over a tau range of about 1e24 s";
# the text's numbers, not in config.yaml's paper layer.
PAPER_G_SPAN_DECADES = 3.0
PAPER_TAU_SPAN_DECADES = 24.0

# The band inside which smpvisco.analysis.claims.verdicts calls each number reproduced; residual =
# gap / band (relative gaps for the moduli).
RESIDUAL_SCALES = {
    "G_eq": 0.05,
    "kappa": 0.05,
    "G_span_decades": 0.5,
    "tau_span_decades": 2.0,
    "onset_C": 5.0,
    "end_C": 5.0,
}
NUMBERS = tuple(RESIDUAL_SCALES)

# A constraint beside the paper's numbers: the virtual specimen must stay one whose
# identification the project's checks pass. The check kappa_vs_truth of
# tests/tolerances.yaml (2 %) fails first on a broad spectrum: the paper's rule takes kappa
# from the largest measured modulus, which falls below the truth's glassy modulus once the
# glass transition's fast tail leaves the coldest segment's window (the shipped truth:
# -1.5 % noise-free, -1.2 % on its noisy data; a two-process fit to claims 1-3 alone: -6 %).
# Residual: zero while the noise-free error is within KAPPA_TRUTH_SAFE (the check's 2 %
# less 0.5 % for the noise realisation, which moved the shipped truth's kappa by 0.3 %),
# then one per KAPPA_TRUTH_SCALE beyond.
KAPPA_TRUTH_CHECK = 0.02
KAPPA_TRUTH_SAFE = 0.015
KAPPA_TRUTH_SCALE = 0.005
CONSTRAINTS = ("kappa_vs_truth",)
RESIDUAL_KEYS = NUMBERS + CONSTRAINTS

# The config sections the measurement reads (and the paper values the targets take).
CONFIG_SECTIONS = ("ingest", "mastercurve", "spectrum", "prony", "prony_least_squares", "dma")
PAPER_KEYS = ("G_eq", "kappa", "transition_span_C", "shift_polynomial")


def dma_inputs(config: dict) -> dict:
    """Only what the calibration may read of a workflow config (module docstring)."""
    sections = {key: config[key] for key in CONFIG_SECTIONS if key in config}
    paper = config.get("paper") or {}
    sections["paper"] = {key: paper[key] for key in PAPER_KEYS if paper.get(key) is not None}
    missing = [k for k in PAPER_KEYS if k not in sections["paper"]]
    if missing:
        raise ValueError(f"calibration needs paper.{', paper.'.join(missing)} in the config")
    return sections


@dataclass(frozen=True)
class Targets:
    """The paper's DMA numbers the calibration aims at."""

    G_eq: float
    kappa: float
    G_span_decades: float
    tau_span_decades: float
    onset_C: float
    end_C: float

    @classmethod
    def from_paper(cls, paper: dict) -> Targets:
        onset, end = paper["transition_span_C"]
        return cls(
            G_eq=float(paper["G_eq"]),
            kappa=float(paper["kappa"]),
            G_span_decades=PAPER_G_SPAN_DECADES,
            tau_span_decades=PAPER_TAU_SPAN_DECADES,
            onset_C=float(onset),
            end_C=float(end),
        )

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in NUMBERS}


def _raw_segments(spec: truth_file.VirtualSpecimen) -> list[RawSegment]:
    """The exact virtual segments as the segment reader would hand them over."""
    out = []
    for seg in virtual.noise_free_segments(spec):
        n = seg["time"].size
        out.append(
            RawSegment(
                source=f"noise-free segment {seg['segment']}",
                segment=seg["segment"],
                time_s=seg["time"],
                temperature_C=np.full(n, float(seg["temperature"])),
                rows=np.arange(1, n + 1),
                stress_MPa=seg["stress"],
                strain=seg["strain"],
                rise_time_s=spec.protocol.rise_time,
                rise_time_source="metadata",
            )
        )
    return out


def measure(spec: truth_file.VirtualSpecimen, config: dict) -> dict:
    """The DMA numbers of claims 1-3 the workflow would identify from ``spec``'s
    noise-free measurement (module docstring), with the transition metrics behind them.

    Parameters
    ----------
    spec : VirtualSpecimen
        The candidate truth.
    config : dict
        A workflow config; only :func:`dma_inputs` of it is read.

    Returns
    -------
    dict
        ``G_eq``, ``kappa`` (MPa), ``G_span_decades``, ``tau_span_decades``, ``onset_C``,
        ``end_C``, ``kappa_vs_truth`` (identified / truth kappa - 1), ``end_rule``,
        ``tan_delta_peak_C``, ``tan_delta_valley_C``.
    """
    cfg = dma_inputs(config)
    ing = cfg["ingest"]
    frame, _ = prepare_segments(
        _raw_segments(spec),
        ing["trim_rise_times"],
        ing["min_time_s"],
        ing["points_per_decade"],
        ing["min_points"],
        ing["temperature_tolerance_C"],
    )
    # the DMA numbers come from the card alone: no bands, so neither the shift law's
    # model-form record nor the two-process fit (seconds per call, and the calibration's
    # screen calls this once per draw)
    result = identify(frame, cfg, source=f"noise-free {spec.name}", model_form=False)
    master = result.shift.master_curve
    card = card_metrics(
        result.series, (master["log10_t_reduced"].to_numpy(), master["log10_E"].to_numpy())
    )
    d = cfg["dma"]
    T_min, T_max = temperature_range(d, result.shift.factors["temperature_C"])
    sweep = dma.sweep(
        result.series, d["frequency_hz"], T_min, T_max, d["dT"], cell_average=d["cell_average"]
    )
    tr = dma.transition_metrics(
        sweep, fraction=d["transition_fraction"], min_prominence=d["min_prominence"]
    )
    return {
        "G_eq": float(card["G_eq"]),
        "kappa": float(card["kappa"]),
        "G_span_decades": float(card["log10_G_range_decades"]),
        "tau_span_decades": float(card["log10_tau_span_98_decades"]),
        "onset_C": float(tr["onset_C"]),
        "end_C": float(tr["end_C"]),
        "kappa_vs_truth": float(card["kappa"]) / spec.kappa - 1.0,
        "end_rule": tr["end_rule"],
        "tan_delta_peak_C": float(tr["tan_delta_peak_C"]),
        "tan_delta_valley_C": float(tr["tan_delta_valley_C"]),
    }


def kappa_constraint(error: float) -> float:
    """The constraint's residual for a relative kappa error (``KAPPA_TRUTH_*``)."""
    return max(0.0, abs(error) - KAPPA_TRUTH_SAFE) / KAPPA_TRUTH_SCALE


def residuals(measured: dict, targets: Targets) -> np.ndarray:
    """Gap of each number (relative for the moduli) over its claim's band, then the
    constraint (RESIDUAL_KEYS order).

    A number the chain could not compute (no tan d crossing) counts as 10 bands off, so
    the search walks back rather than stopping on a NaN.
    """
    out = []
    for key in NUMBERS:
        value, target = measured[key], getattr(targets, key)
        gap = value / target - 1.0 if key in ("G_eq", "kappa") else value - target
        out.append(gap / RESIDUAL_SCALES[key] if math.isfinite(gap) else FAILED_RESIDUAL)
    out.append(kappa_constraint(measured["kappa_vs_truth"]))
    return np.asarray(out)


# residual of a number the chain could not compute, or of every number when the chain
# refuses the candidate truth: ten claim bands off
FAILED_RESIDUAL = 10.0


# --- coordinates -----------------------------------------------------------------------


def to_coordinates(spec: truth_file.VirtualSpecimen) -> np.ndarray:
    """``x`` of a truth (module docstring)."""
    x = [math.log10(spec.E_inf), math.log10(spec.E_neq_total)]
    for p in spec.processes:
        x += [p.center_log10_tau, math.log10(p.width_decades)]
    w0 = spec.processes[0].weight
    x += [math.log(p.weight / w0) for p in spec.processes[1:]]
    return np.asarray(x, dtype=float)


def from_coordinates(x, template: truth_file.VirtualSpecimen) -> truth_file.VirtualSpecimen:
    """The truth at ``x``: ``template`` with its moduli and processes replaced."""
    x = np.asarray(x, dtype=float)
    k = len(template.processes)
    logits = np.concatenate([[0.0], x[2 + 2 * k :]])
    weights = np.exp(logits - logits.max())
    weights /= weights.sum()
    processes = tuple(
        replace(
            p,
            center_log10_tau=float(x[2 + 2 * i]),
            width_decades=float(10.0 ** x[3 + 2 * i]),
            weight=float(weights[i]),
        )
        for i, p in enumerate(template.processes)
    )
    return replace(
        template,
        E_inf=float(10.0 ** x[0]),
        E_neq_total=float(10.0 ** x[1]),
        processes=processes,
    )


def per_coordinate(values: dict, k: int) -> np.ndarray:
    """``values`` by coordinate kind, laid out as the coordinates of ``k`` processes."""
    v = values
    return np.asarray(
        [v["log_modulus"]] * 2 + [v["centre"], v["log_width"]] * k + [v["log_weight"]] * (k - 1)
    )
