"""Figures of the identification chain (paper Figs. 1-3).

Each function takes in-memory results (frames, series, shift functions) and returns a
matplotlib Figure; file I/O stays in the workflow scripts.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SYNTHETIC_NOTE = "virtual specimen (synthetic data)"


def _temperature_colours(temperatures):
    temperatures = np.asarray(temperatures, dtype=float)
    span = np.ptp(temperatures) or 1.0
    return plt.cm.coolwarm((temperatures - temperatures.min()) / span)


def fig1_master_curve(master_curve, series, *, dataset_label: str = ""):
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

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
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
    return fig


def fig2_shift_factors(shift_factors, fits: dict, paper_shift=None, *, T_ref: float):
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

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(6.2, 4.4), constrained_layout=True)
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
    for name, shift in fits.items():
        ax.plot(T_line, shift.log10a(T_line), styles.get(name, ":"), label=f"{name} fit")
    if paper_shift is not None:
        ax.plot(T_line, paper_shift.log10a(T_line), "k:", lw=1.6, label="paper eq. (10)")
    ax.axvline(T_ref, color="grey", lw=0.6)
    ax.set_xlabel("temperature [°C]")
    ax.set_ylabel(r"$\log_{10}\,a(T)$")
    ax.set_title(f"shift factors, $T_0$ = {T_ref:g} °C")
    ax.legend()
    return fig


def fig3_dma_sweep(predicted, measured=None, *, frequency_hz: float, measured_label: str = ""):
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
        ax.legend()
    return fig
