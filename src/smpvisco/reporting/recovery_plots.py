"""Figures of the strip shape-memory simulations (paper Figs. 4-6).

Each function takes in-memory results (simulation frames keyed by protocol case, Fig. 4b
snapshots, the Prony spectrum) and returns a matplotlib Figure; file I/O stays in the
workflow scripts. The identified model is drawn solid; the virtual experiment (the same
protocol on a dense Prony discretisation of the synthetic specimen's truth, standing in for
the paper's measured curves) dashed, and always labelled ``VIRTUAL_LABEL``.

Fig. 4b plots the branch stresses per decade of tau, w_i / dx_i with w_i = s_i / sum s and
dx_i the log10 spacing of the grid, so that discretisations of different density (the N-term
model, the dense truth) and the spectrum g_i / dx_i share one axis.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from smpvisco.analysis.recovery import heating_curve, recovery_phase  # noqa: E402
from smpvisco.analysis.recovery_claims import pair_comparison  # noqa: E402
from smpvisco.core.labels import MODEL_LABEL, VIRTUAL_LABEL  # noqa: E402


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

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(12, 5.0), constrained_layout=True)
    cases = sorted(programming, key=programming.get, reverse=True)
    colours = dict(zip(cases, _colours(len(cases), "plasma"), strict=True))
    for case in cases:
        label = f"$T_d$ = {programming[case]:g} °C"
        curve = heating_curve(model[case], recovery_segment)
        ax_a.plot(curve["temperature_C"], 100 * curve["strain"], "-", color=colours[case])
        if virtual:
            v = heating_curve(virtual[case], recovery_segment)
            ax_a.plot(v["temperature_C"], 100 * v["strain"], "--", color=colours[case], lw=1.6)
        ax_a.plot([], [], "s", color=colours[case], label=label)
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


def fig5_multi_stage(model, virtual=None, *, unload_segment: str = "unload"):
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
        ncol=3,
        fontsize=8.5,
        frameon=False,
    )
    return fig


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

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    curves, vcurves = _fig6_curves(ax_a, model, virtual, pairs, recovery_segment)

    def name(pair):
        return " vs ".join(f"({pairs[c][0]:g}, {pairs[c][1]:g})" for c in pair)

    for pair, colour, key, paper in (
        (separation_pair, "tab:purple", "separation_C", paper_separation_C),
        (merge_pair, "tab:green", "merge_C", paper_merge_C),
    ):
        sets = [(curves, "-")] + ([(vcurves, "--")] if virtual else [])
        for source, ls in sets:
            grid, diff = _abs_difference(*(source[c] for c in pair), measure)
            ax_b.plot(grid, diff, ls, color=colour, label=name(pair) if ls == "-" else None)
        found = pair_comparison(curves[pair[0]], curves[pair[1]], threshold, measure)[key]
        what = key.split("_")[0]
        if np.isfinite(found):
            ax_b.axvline(found, color=colour, lw=0.9, label=f"{what}: {found:.1f} °C (model)")
        if paper is not None:
            ax_b.axvline(paper, color=colour, lw=1.1, ls=":", label=f"{what}: {paper:g} °C (paper)")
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


def _fig6_curves(ax, model, virtual, pairs, recovery_segment):
    """Panel (a) of Fig. 6; returns the heating curves of the model and the virtual runs."""
    cases = list(pairs)
    colours = dict(zip(cases, _colours(len(cases), "tab10"), strict=True))
    curves, vcurves = {}, {}
    for case in cases:
        label = f"$T_1$ = {pairs[case][0]:g} °C, $T_2$ = {pairs[case][1]:g} °C"
        curves[case] = heating_curve(model[case], recovery_segment)
        ax.plot(curves[case]["temperature_C"], 100 * curves[case]["strain"], color=colours[case])
        if virtual:
            vcurves[case] = heating_curve(virtual[case], recovery_segment)
            ax.plot(
                vcurves[case]["temperature_C"],
                100 * vcurves[case]["strain"],
                "--",
                color=colours[case],
                lw=1.6,
            )
        ax.plot([], [], "s", color=colours[case], label=label)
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
