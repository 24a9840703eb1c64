"""Figures of the strip shape-memory simulations (paper Figs. 4-6).

Each function takes in-memory results (simulation frames keyed by protocol case, Fig. 4b
snapshots, the Prony spectrum) and returns a matplotlib Figure; file I/O stays in the
workflow scripts. The identified model is drawn solid; the virtual experiment (the same
protocol on a dense Prony discretisation of the synthetic specimen's truth, standing in for
the paper's measured curves) dashed, and always labelled ``VIRTUAL_LABEL``.

Given the strip bands (``results/uncertainty/strip_bands.json``: the protocols run on the
replicate cards of the bootstrap), the recovery curves carry their 90 % bands and the
temperatures at 10/50/90 % recovery, the separation and the merge temperature their 90 %
intervals.

Fig. 4b plots the branch stresses per decade of tau, w_i / dx_i with w_i = s_i / sum s and
dx_i the log10 spacing of the grid, so that discretisations of different density (the N-term
model, the dense truth) and the spectrum g_i / dx_i share one axis.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from smpvisco.analysis.claims.recovery import heating_curve, recovery_phase  # noqa: E402
from smpvisco.analysis.claims.recovery_claims import pair_comparison  # noqa: E402
from smpvisco.core.labels import MODEL_LABEL, VIRTUAL_LABEL  # noqa: E402
from smpvisco.reporting.uncertainty_plots import (  # noqa: E402
    band_edges,
    band_name,
    fill_band,
)


def _colours(n, cmap="viridis"):
    return [plt.get_cmap(cmap)(x) for x in np.linspace(0.1, 0.85, max(n, 1))]


def per_decade(log10_tau, weights):
    """Normalised weights divided by the local log10 spacing (a density per decade).

    Parameters
    ----------
    log10_tau : array_like
        Relaxation times, log10 s.
    weights : array_like
        One weight per time (branch stresses or moduli).

    Returns
    -------
    numpy.ndarray
        Density per decade: weight_i / sum(weights) / (local spacing of log10 tau_i).
    """
    x = np.asarray(log10_tau, float)
    w = np.asarray(weights, float)
    w = w / w.sum()
    return w / np.abs(np.gradient(x))


def _style_legend(ax, with_virtual, **kw):
    """A legend with one entry per curve plus the line-style key."""
    handles, labels = ax.get_legend_handles_labels()
    handles.append(plt.Line2D([], [], color="k", ls="-"))
    labels.append(MODEL_LABEL)
    if with_virtual:
        handles.append(plt.Line2D([], [], color="k", ls="--"))
        labels.append(VIRTUAL_LABEL)
    ax.legend(handles, labels, **kw)


def _level_intervals(ax, entry: dict, colour) -> list[float]:
    """The 90 % intervals of the temperatures at 10/50/90 % recovery of one case, drawn on
    its median curve; returns their widths."""
    x, median = entry["curve_x"], entry["curve_strain"]["median"]
    widths = []
    for key in sorted(k for k in entry if k.startswith("T_recovery_")):
        lo, hi, _ = band_edges(entry[key])
        centre = entry[key]["median"][0]
        if not np.all(np.isfinite([lo[0], hi[0], centre])):
            continue
        y = 100 * np.interp(centre, x, median)
        xerr = [[centre - lo[0]], [hi[0] - centre]]
        ax.errorbar(centre, y, xerr=xerr, fmt="|", ms=9, capsize=3, lw=1.4, color=colour)
        widths.append(hi[0] - lo[0])
    return widths


def _band_legend_entries(ax, bands: dict, widths: list[float]):
    """Legend entries of the strain bands and the recovery-temperature intervals."""
    curve = next(iter(bands["cases"].values()))["curve_strain"]
    _, _, kind = band_edges(curve)
    ax.fill_between(
        [],
        [],
        [],
        color="0.6",
        alpha=0.4,
        lw=0,
        label=f"90 % band, {band_name(curve, kind)}, {bands['n_replicates']} replicate cards",
    )
    if widths:
        ax.plot(
            [],
            [],
            "|",
            ms=9,
            color="0.3",
            label=f"T at 10/50/90 % recovery: 90 % interval (widest {max(widths):.2g} °C)",
        )


def _heating_curves(ax, model, virtual, labels: dict, colours: dict, *, segment, bands=None):
    """Panel (a) of Figs. 4 and 6: the strain of each case in the heating ``segment`` (the
    virtual experiment dashed) and, given the strip bands, its 90 % band and intervals.

    Returns the heating curves of the model and of the virtual experiment by case."""
    curves, vcurves, widths = {}, {}, []
    for case, label in labels.items():
        curves[case] = heating_curve(model[case], segment)
        ax.plot(curves[case]["temperature_C"], 100 * curves[case]["strain"], color=colours[case])
        if virtual:
            vcurves[case] = heating_curve(virtual[case], segment)
            v = vcurves[case]
            ax.plot(v["temperature_C"], 100 * v["strain"], "--", color=colours[case], lw=1.6)
        ax.plot([], [], "s", color=colours[case], label=label)
        if bands is not None:
            entry = bands["cases"][case]
            fill_band(
                ax,
                entry["curve_x"],
                entry["curve_strain"],
                scale=100.0,
                color=colours[case],
                alpha=0.3,
            )
            widths += _level_intervals(ax, entry, colours[case])
    if bands is not None:
        _band_legend_entries(ax, bands, widths)
    return curves, vcurves


def fig4_temperature_memory(
    model: dict,
    virtual: dict | None,
    programming: dict,
    distributions: dict,
    virtual_distributions: dict | None,
    spectrum: tuple,
    *,
    virtual_spectrum: tuple | None = None,
    recovery_segment: str = "recover",
    snapshot_label: str = "end of cooling",
    bands: dict | None = None,
):
    """Paper Fig. 4: (a) strain against temperature in the final heating for each Td;
    (b) normalised branch stresses over tau_i at the snapshot, with the normalised spectrum G_i.

    Parameters
    ----------
    model : dict
        case -> history frame of the identified model.
    virtual : dict or None
        case -> history frame of the virtual experiment.
    programming : dict
        case -> programming temperature Td.
    distributions, virtual_distributions : dict (the second or None)
        case -> (tau_i, branch stress_i) at the snapshot: model, virtual experiment.
    spectrum, virtual_spectrum : tuple (the second optional)
        (tau_i, G_i) of the identified model and of the truth material.
    recovery_segment : str
        The heating segment of panel (a).
    snapshot_label : str
        When the distributions were taken, for the legend.
    bands : dict, optional
        The strip bands: 90 % bands of the curves and intervals of the recovery
        temperatures in panel (a).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(12, 5.0), constrained_layout=True)
    cases = sorted(programming, key=programming.get, reverse=True)
    colours = dict(zip(cases, _colours(len(cases), "plasma"), strict=True))
    labels = {case: f"$T_d$ = {programming[case]:g} °C" for case in cases}
    _heating_curves(ax_a, model, virtual, labels, colours, segment=recovery_segment, bands=bands)
    for case, label in labels.items():
        tau, stress = distributions[case]
        x = np.log10(tau)
        ax_b.plot(x, per_decade(x, stress), "o-", ms=3.5, color=colours[case], label=label)
        if virtual_distributions:
            tau_v, stress_v = virtual_distributions[case]
            xv = np.log10(tau_v)
            ax_b.plot(xv, per_decade(xv, stress_v), "--", color=colours[case], lw=1.2)
    x = np.log10(spectrum[0])
    ax_b.plot(
        x, per_decade(x, spectrum[1]), "s-", ms=3, color="0.45", label=r"spectrum $G_i$ (model)"
    )
    if virtual_spectrum is not None:
        xv = np.log10(virtual_spectrum[0])
        ax_b.plot(xv, per_decade(xv, virtual_spectrum[1]), "--", color="0.45", lw=1.0)
    ax_a.set_xlabel("temperature [°C]")
    ax_a.set_ylabel("strain [%]")
    ax_a.set_title("(a) free recovery during heating")
    # below the axes: the curves fill the plot area from corner to corner
    _style_legend(
        ax_a,
        bool(virtual),
        loc="upper center",
        bbox_to_anchor=(0.5, -0.13),
        ncol=3,
        fontsize=8.5,
        frameon=False,
    )
    ax_b.set_xlabel(r"$\log_{10}\,\tau_i^{ref}$ [s]")
    ax_b.set_ylabel("normalised branch stress per decade")
    ax_b.set_title(f"(b) non-equilibrium stresses at the {snapshot_label}")
    _style_legend(ax_b, bool(virtual_distributions), loc="upper left", fontsize=8.5)
    ax_b.set_ylim(bottom=0)
    return fig


def _hold_spans(frame, unload_segment):
    phase = recovery_phase(frame, unload_segment)
    spans = []
    for name in phase["segment"].unique():
        rows = phase[(phase["segment"] == name) & (phase["segment_kind"] == "hold")]
        if len(rows) and name != unload_segment:
            spans.append((rows["time_s"].iloc[0], rows["time_s"].iloc[-1]))
    return spans


def fig5_multi_stage(
    model, virtual=None, *, unload_segment: str = "unload", bands=None, case: str = ""
):
    """Paper Fig. 5: strain (left axis) and temperature (right axis) against time, holds
    shaded.

    Parameters
    ----------
    model : pandas.DataFrame
        History of the identified model.
    virtual : pandas.DataFrame, optional
        History of the virtual experiment.
    unload_segment : str
        The unloading segment; the holds after it are shaded.
    bands : dict, optional
        The strip bands: the 90 % band of the strain of ``case`` and the 90 % intervals of
        its temperatures at 10/50/90 % recovery (on the temperature axis).
    case : str
        The multi-stage case in ``bands``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(8.5, 4.6), constrained_layout=True)
    minutes = 60.0
    for start, end in _hold_spans(model, unload_segment):
        ax.axvspan(start / minutes, end / minutes, color="0.92", lw=0)
    ax.plot(model["time_s"] / minutes, 100 * model["strain"], "-", color="tab:blue", label="strain")
    if virtual is not None:
        ax.plot(virtual["time_s"] / minutes, 100 * virtual["strain"], "--", color="tab:blue")
    ax_T = ax.twinx()
    ax_T.plot(model["time_s"] / minutes, model["temperature_C"], ":", color="tab:red", lw=1.6)
    ax.plot([], [], ":", color="tab:red", label="temperature (right axis)")
    if bands is not None:
        _multi_stage_bands(ax, ax_T, recovery_phase(model, unload_segment), bands, case)
    ax.plot([], [], "s", color="0.92", ms=10, label="isothermal holds")
    ax.set_xlabel("time [min]")
    ax.set_ylabel("strain [%]", color="tab:blue")
    ax_T.set_ylabel("temperature [°C]", color="tab:red")
    ax.set_ylim(bottom=0)
    ax.set_title("multi-stage free recovery")
    _style_legend(
        ax,
        virtual is not None,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.13),
        ncol=3 if bands is None else 2,
        fontsize=8.5,
        frameon=False,
    )
    return fig


def _multi_stage_bands(ax, ax_T, phase, bands: dict, case: str):
    """Fig. 5's bands: the strain (against time after the unloading, where the recovery
    ``phase`` starts) and the recovery temperatures on the temperature axis."""
    entry = bands["cases"][case]
    minutes = 60.0
    x = (phase["time_s"].iloc[0] + np.asarray(entry["curve_x"])) / minutes
    fill_band(
        ax,
        x,
        entry["curve_strain"],
        scale=100.0,
        color="tab:blue",
        alpha=0.3,
        label=f"strain: 90 % band ({{kind}}, {bands['n_replicates']} cards)",
    )
    drawn = False
    for key in sorted(k for k in entry if k.startswith("T_recovery_")):
        lo, hi, _ = band_edges(entry[key])
        if np.isfinite(lo[0]) and np.isfinite(hi[0]):
            ax_T.axhspan(lo[0], hi[0], color="tab:red", alpha=0.25, lw=0.8)
            drawn = True
    if drawn:
        label = "T at 10/50/90 % recovery: 90 % intervals (right axis)"
        ax.plot([], [], "s", color="tab:red", alpha=0.4, label=label)


def fig6_dual_programming(
    model: dict,
    virtual: dict | None,
    pairs: dict,
    *,
    separation_pair,
    merge_pair,
    threshold: float,
    measure: str = "strain",
    recovery_segment: str = "recover",
    paper_separation_C: float | None = None,
    paper_merge_C: float | None = None,
    bands: dict | None = None,
):
    """Paper Fig. 6: (a) strain against temperature in the final heating for each (T1, T2)
    pair; (b) |difference| of ``measure`` for the separation and the merge pair, with the
    threshold.

    Parameters
    ----------
    model : dict
        case -> history frame of the identified model.
    virtual : dict or None
        case -> history frame of the virtual experiment.
    pairs : dict
        case -> (T1, T2).
    separation_pair, merge_pair : sequence of str
        The two cases compared for the separation and for the merge (claim 7).
    threshold : float
        |difference| that counts as separated.
    measure : str
        ``strain``, ``recovered_strain`` or ``recovery_ratio``.
    recovery_segment : str
        The heating segment.
    paper_separation_C, paper_merge_C : float, optional
        The paper's temperatures, marked in panel (b).
    bands : dict, optional
        The strip bands: 90 % bands of the curves and intervals of the recovery
        temperatures in (a); 90 % intervals of the separation and merge in (b).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    curves, vcurves = _fig6_curves(ax_a, model, virtual, pairs, recovery_segment, bands)

    for pair, colour, key, paper in (
        (separation_pair, "tab:purple", "separation_C", paper_separation_C),
        (merge_pair, "tab:green", "merge_C", paper_merge_C),
    ):
        sets = [(curves, "-")] + ([(vcurves, "--")] if virtual else [])
        for source, ls in sets:
            grid, diff = _abs_difference(*(source[c] for c in pair), measure)
            ax_b.plot(
                grid, diff, ls, color=colour, label=_pair_name(pairs, pair) if ls == "-" else None
            )
        found = pair_comparison(curves[pair[0]], curves[pair[1]], threshold, measure)[key]
        what = key.split("_")[0]
        if np.isfinite(found):
            ax_b.axvline(found, color=colour, lw=0.9, label=f"{what}: {found:.1f} °C (model)")
        if paper is not None:
            ax_b.axvline(paper, color=colour, lw=1.1, ls=":", label=f"{what}: {paper:g} °C (paper)")
        if bands is not None and key in bands:
            _interval_span(ax_b, bands[key], colour, what)
    ax_b.axhline(threshold, color="k", lw=0.8, ls="-.", label=f"threshold {threshold:g}")
    ax_b.set_xlabel("temperature [°C]")
    ax_b.set_ylabel(f"|difference| of {measure.replace('_', ' ')}")
    ax_b.set_title("(b) separation and merging of the recovery curves")
    _style_legend(
        ax_b,
        bool(virtual),
        loc="upper center",
        bbox_to_anchor=(0.5, -0.13),
        ncol=3,
        fontsize=8,
        frameon=False,
    )
    ax_b.set_ylim(bottom=0)
    return fig


def _pair_name(pairs: dict, pair) -> str:
    return " vs ".join(f"({pairs[c][0]:g}, {pairs[c][1]:g})" for c in pair)


def _interval_span(ax, entry: dict, colour, what: str):
    """The 90 % interval of a temperature (separation, merge) as a shaded span."""
    lo, hi, _ = band_edges(entry)
    if np.isfinite(lo[0]) and np.isfinite(hi[0]):
        label = f"{what}: 90 % interval {lo[0]:.1f}-{hi[0]:.1f} °C"
        ax.axvspan(lo[0], hi[0], color=colour, alpha=0.2, lw=0.8, label=label)


def _fig6_curves(ax, model, virtual, pairs, recovery_segment, bands=None):
    """Panel (a) of Fig. 6; returns the heating curves of the model and the virtual runs."""
    cases = list(pairs)
    colours = dict(zip(cases, _colours(len(cases), "tab10"), strict=True))
    labels = {c: f"$T_1$ = {pairs[c][0]:g} °C, $T_2$ = {pairs[c][1]:g} °C" for c in cases}
    curves, vcurves = _heating_curves(
        ax, model, virtual, labels, colours, segment=recovery_segment, bands=bands
    )
    ax.set_xlabel("temperature [°C]")
    ax.set_ylabel("strain [%]")
    ax.set_title("(a) free recovery after dual programming")
    _style_legend(ax, bool(virtual), loc="upper right", fontsize=8.5)
    return curves, vcurves


def _abs_difference(a, b, measure):
    """|a - b| of ``measure`` on 600 temperatures of the two curves' common range."""
    grid = np.linspace(
        max(a["temperature_C"].min(), b["temperature_C"].min()),
        min(a["temperature_C"].max(), b["temperature_C"].max()),
        600,
    )
    diff = np.abs(
        np.interp(grid, a["temperature_C"], a[measure])
        - np.interp(grid, b["temperature_C"], b[measure])
    )
    return grid, diff
