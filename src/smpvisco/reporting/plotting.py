"""Figures of the identification chain (paper Figs. 1-3).

Each function takes in-memory results (frames, series, shift functions) and returns a
matplotlib Figure; file I/O stays in the workflow scripts. Given the bootstrap bands
(``results/uncertainty/bands.json``), each figure also draws the 90 % bands of its
quantities: the total band (noise plus the card's error) and the noise band.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from smpvisco.reporting.uncertainty_plots import (  # noqa: E402
    BAND_NAMES,
    band_edges,
    band_name,
    fill_band,
)

SYNTHETIC_NOTE = "virtual specimen (synthetic data)"


def _temperature_colours(temperatures):
    temperatures = np.asarray(temperatures, dtype=float)
    span = np.ptp(temperatures) or 1.0
    return plt.cm.coolwarm((temperatures - temperatures.min()) / span)


def fig1_master_curve(master_curve, series, *, dataset_label: str = "", bands=None):
    """Paper Fig. 1: (a) shifted segments, the master curve and the discrete model; (b) G_i
    against tau_i.

    Parameters
    ----------
    master_curve : pandas.DataFrame
        ``results/mastercurve/master_curve.csv`` (segment, temperature_C, log10_t_reduced,
        log10_E).
    series : PronySeries
        The material card.
    dataset_label : str
        Name of the data set in the legend.
    bands : dict, optional
        The bootstrap bands: a panel below (a) draws the 90 % bands of the card's E(t)
        about the card (they are far narrower than the axis of panel (a)); panel (b) the
        90 % interval of each term.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if bands is None:
        fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    else:
        axes = plt.figure(figsize=(11, 6.4), constrained_layout=True).subplot_mosaic(
            [["a", "b"], ["d", "b"]], height_ratios=(2.2, 1)
        )
        ax_a, ax_b = axes["a"], axes["b"]
        fig = ax_a.figure
        _modulus_band_panel(axes["d"], master_curve, series, bands)
    temps = master_curve.groupby("segment")["temperature_C"].first()
    colours = dict(zip(temps.index, _temperature_colours(temps.values), strict=True))
    for segment, part in master_curve.groupby("segment"):
        ax_a.plot(
            part["log10_t_reduced"],
            part["log10_E"],
            "o",
            ms=3.0,
            mew=0,
            color=colours[segment],
        )
    log_t = np.linspace(
        master_curve["log10_t_reduced"].min() - 1, master_curve["log10_t_reduced"].max() + 1, 600
    )
    ax_a.plot(
        log_t,
        np.log10(series.relaxation_modulus(10.0**log_t)),
        "k--",
        lw=1.0,
        label=f"discrete model, N = {len(series.tau)}",
    )
    sm = plt.cm.ScalarMappable(cmap="coolwarm", norm=plt.Normalize(temps.min(), temps.max()))
    fig.colorbar(sm, ax=ax_a, label="segment temperature [°C]")
    ax_a.set_xlabel(r"$\log_{10}\,t/a_T$ [s]")
    ax_a.set_ylabel(r"$\log_{10}\,E$ [MPa]")
    ax_a.set_title(f"(a) master curve at $T_0$ = {series.T_ref:g} °C {dataset_label}")
    ax_a.legend(loc="lower left")
    ax_b.semilogy(np.log10(series.tau), series.G, "o-", ms=4)
    ax_b.set_xlabel(r"$\log_{10}\,\tau_i^{ref}$ [s]")
    ax_b.set_ylabel(r"$G_i^{neq}$ [MPa]")
    ax_b.set_title("(b) discrete relaxation spectrum")
    if bands is not None and len(bands.get("E", {}).get("median", [])) == len(series.E):
        _term_intervals(ax_b, series, bands["E"])
    return fig


def _term_intervals(ax, series, entry: dict):
    """The 90 % interval of each term E_i over the replicate cards (terms matched by index,
    as the bootstrap stacks them), drawn on G_i by the card's own G_i / E_i. The terms
    carry no estimate of the card's error: the noise band."""
    lo, hi, kind = band_edges(entry, kind="noise")
    ratio = series.G / series.E
    relative = float(np.nanmax((hi - lo) / 2.0 / np.asarray(entry["median"])))
    ax.vlines(
        np.log10(series.tau),
        ratio * lo,
        ratio * hi,
        color="k",
        lw=3.0,
        alpha=0.5,
        label=f"90 % interval of each term, {BAND_NAMES[kind]} (widest +-{100 * relative:.1g} %)",
    )
    ax.legend(fontsize=8)


def _modulus_band_panel(ax, master_curve, series, bands: dict):
    """Deviations from the card's log10 E(t): its 90 % bands (total, noise) and the master
    curve (the card's own error, which the total band is meant to cover)."""
    x = np.asarray(bands["grid"]["log10_t"], dtype=float)
    card = np.log10(series.relaxation_modulus(10.0**x))
    for kind, colour, alpha in (("total", "tab:green", 0.35), ("noise", "darkgreen", 0.9)):
        lo, hi, got = band_edges(bands["log10_E"], kind=kind)
        if got != kind:
            continue
        half = float(np.nanmax(hi - lo)) / 2.0
        ax.fill_between(
            x,
            lo - card,
            hi - card,
            color=colour,
            alpha=alpha,
            lw=0,
            label=f"90 % band, {band_name(bands['log10_E'], kind)} (half-width <= {half:.1g})",
        )
    t = master_curve["log10_t_reduced"].to_numpy()
    residual = master_curve["log10_E"].to_numpy() - np.log10(series.relaxation_modulus(10.0**t))
    ax.plot(t, residual, ".", ms=1.5, color="0.4", label="master curve")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel(r"$\log_{10}\,t/a_T$ [s]")
    ax.set_ylabel("minus card [decades]")
    ax.legend(
        fontsize=7.5, title=f"{bands['n_replicates']} bootstrap replicates", title_fontsize=7.5
    )


def fig2_shift_factors(
    shift_factors, fits: dict, paper_shift=None, *, T_ref: float, bands=None, selected=None
):
    """Paper Fig. 2: shift factors with uncertainty, the fitted shift functions and the
    paper's eq. 10.

    Parameters
    ----------
    shift_factors : pandas.DataFrame
        ``shift_factors.csv`` (temperature_C, log10_aT, log10_aT_std).
    fits : dict
        Label -> ShiftFunction of each fitted shift function.
    paper_shift : ShiftFunction, optional
        The paper's eq. 10, drawn for comparison.
    T_ref : float
        Reference temperature, degC.
    bands : dict, optional
        The bootstrap bands: a lower panel draws, about the ``selected`` fit, the 90 %
        intervals of the shift factors and the band of the fitted law (both are far
        narrower than the axis of the upper panel).
    selected : tuple, optional
        ``(name, ShiftFunction)`` of the shift function the card uses (required with
        ``bands``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if bands is None:
        fig, ax = plt.subplots(figsize=(6.2, 4.4), constrained_layout=True)
    else:
        fig, (ax, ax_d) = plt.subplots(
            2, 1, figsize=(6.2, 6.6), sharex=True, height_ratios=(2.2, 1), constrained_layout=True
        )
    T = shift_factors["temperature_C"].to_numpy()
    ax.errorbar(
        T,
        shift_factors["log10_aT"],
        yerr=2 * shift_factors["log10_aT_std"],
        fmt="o",
        ms=4,
        capsize=2,
        label=r"recovered (±2$\sigma$)",
    )
    T_line = np.linspace(T.min(), T.max(), 300)
    styles = {"polynomial": "-", "wlf": "--", "arrhenius": ":"}
    for k, (name, shift) in enumerate(fits.items()):
        colour = f"C{k + 1}"
        ax.plot(
            T_line, shift.log10a(T_line), styles.get(name, ":"), color=colour, label=f"{name} fit"
        )
    if paper_shift is not None:
        ax.plot(T_line, paper_shift.log10a(T_line), "k:", lw=1.6, label="paper eq. (10)")
    ax.axvline(T_ref, color="grey", lw=0.6)
    ax.set_xlabel("temperature [°C]")
    ax.set_ylabel(r"$\log_{10}\,a(T)$")
    ax.set_title(f"shift factors, $T_0$ = {T_ref:g} °C")
    ax.legend()
    if bands is not None:
        ax.set_xlabel("")
        _shift_band_panel(ax_d, shift_factors, selected, bands)
    return fig


def _shift_band_panel(ax, shift_factors, selected: tuple, bands: dict):
    """Deviations from the selected fit: the factors (+-2 sigma), their 90 % bootstrap
    intervals and the 90 % band of the fitted law."""
    selected, reference = selected[0], selected[1].log10a
    T_seg = np.asarray(bands["temperature_C"], dtype=float)
    lo, hi, _ = band_edges(bands["log10_aT"])
    T_grid = np.asarray(bands["grid"]["temperatures_C"], dtype=float)
    fit_lo, fit_hi, _ = band_edges(bands["log10_aT_fit"])
    ax.fill_between(
        T_grid,
        fit_lo - reference(T_grid),
        fit_hi - reference(T_grid),
        color="C1",
        alpha=0.3,
        lw=0,
        label=f"{selected} fit: 90 % band",
    )
    ax.vlines(
        T_seg,
        lo - reference(T_seg),
        hi - reference(T_seg),
        color="C3",
        lw=3.5,
        alpha=0.6,
        label="shift factors: 90 % interval",
    )
    T = shift_factors["temperature_C"].to_numpy()
    ax.errorbar(
        T,
        shift_factors["log10_aT"] - reference(T),
        yerr=2 * shift_factors["log10_aT_std"],
        fmt="o",
        ms=2.5,
        color="C0",
        capsize=1.5,
        lw=0.8,
    )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("temperature [°C]")
    ax.set_ylabel(f"minus {selected} fit")
    ax.legend(
        fontsize=7.5, title=f"{bands['n_replicates']} bootstrap replicates", title_fontsize=7.5
    )


def fig3_dma_sweep(
    predicted, measured=None, *, frequency_hz: float, measured_label: str = "", bands=None
):
    """Paper Fig. 3: (a) storage modulus and (b) tan delta against temperature.

    Parameters
    ----------
    predicted : pandas.DataFrame
        ``sweep.csv`` (eq. 11, raw and averaged over one tau spacing).
    measured : pandas.DataFrame, optional
        A measured sweep (temperature_C, storage_MPa, tan_delta).
    frequency_hz : float
        Frequency of the sweep, for the title.
    measured_label : str
        Legend label of the measurement (e.g. "virtual measurement").
    bands : dict, optional
        The bootstrap bands of E' and tan d (of the sweep averaged over one tau spacing
        when the bands' grid says ``cell_average``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    ax_a.set_yscale("log")
    panels = ((ax_a, "storage_MPa"), (ax_b, "tan_delta"))
    for ax, column in panels:
        if measured is not None:
            ax.plot(
                measured["temperature_C"],
                measured[column],
                ".",
                ms=2.5,
                color="tab:grey",
                label=f"measured {measured_label}".strip(),
            )
        ax.plot(
            predicted["temperature_C"],
            predicted[column],
            "-",
            color="tab:red",
            lw=1.0,
            label="model, eq. (11)",
        )
        if bands is not None:
            _sweep_bands(ax, column, bands)
    if "tan_delta_cell_averaged" in predicted.columns:
        ax_b.plot(
            predicted["temperature_C"],
            predicted["tan_delta_cell_averaged"],
            "--",
            color="k",
            lw=1.2,
            label="model, averaged over one tau spacing",
        )
    ax_a.set_ylabel("storage modulus E' [MPa]")
    ax_b.set_ylabel(r"tan $\delta$")
    for ax, tag in ((ax_a, "(a)"), (ax_b, "(b)")):
        ax.set_xlabel("temperature [°C]")
        ax.set_title(f"{tag} {frequency_hz:g} Hz temperature sweep")
        ax.legend(fontsize=8)
    return fig


def _sweep_bands(ax, column: str, bands: dict):
    """The total and noise 90 % bands of one sweep quantity."""
    T = bands["grid"]["temperatures_C"]
    averaged = " of the averaged sweep" if bands["grid"].get("cell_average") else ""
    entry = bands[column]
    fill_band(ax, T, entry, color="tab:red", alpha=0.25, label=f"90 % band{averaged}, {{kind}}")
    if "total_lo_90" in entry:
        fill_band(ax, T, entry, kind="noise", color="darkred", alpha=0.6, label="90 % band, {kind}")
