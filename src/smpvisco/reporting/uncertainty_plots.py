"""Bootstrap bands of the identification (``smpvisco.analysis.uncertainty``) as one figure.

The bands are narrow against the quantities themselves (a hundredth of a decade on E(t)),
so every panel shows them as deviations from the bootstrap median.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

BAND_LEVEL = 90  # the level the figures of the paper draw (the report judges at 95 %)
BAND_NAMES = {"total": "noise + card error", "noise": "noise only"}
# a least-squares card has no model-form reference: its total band is noise + discretisation
NO_MODEL_FORM = "noise + discretisation error (no model-form reference)"


def band_name(entry: dict, kind: str) -> str:
    """The legend's name of a band of ``entry``: :data:`BAND_NAMES`, and for a total band
    without a model-form error (``model_form_error: None``) :data:`NO_MODEL_FORM`.

    Parameters
    ----------
    entry : dict
        A quantity of ``bands.json`` or ``strip_bands.json``.
    kind : str
        ``total`` or ``noise`` (as :func:`band_edges` returns it).

    Returns
    -------
    str
    """
    if kind == "total" and "model_form_error" in entry and entry["model_form_error"] is None:
        return NO_MODEL_FORM
    return BAND_NAMES[kind]


def band_edges(entry: dict, pct: int = BAND_LEVEL, *, kind: str = "total"):
    """The ``pct`` % band of one bands entry as arrays.

    Parameters
    ----------
    entry : dict
        A quantity of ``bands.json`` or ``strip_bands.json`` (``lo_<pct>``, ``hi_<pct>``
        and, where the card's error was added, ``total_lo_<pct>``, ``total_hi_<pct>``).
    pct : int
        The level in percent.
    kind : str
        ``total`` (the total band where the entry has one, else the noise band) or
        ``noise``.

    Returns
    -------
    tuple
        ``(lo, hi, kind)``: float arrays and the kind of band they are.
    """
    if kind == "total" and f"total_lo_{pct}" in entry:
        lo, hi = entry[f"total_lo_{pct}"], entry[f"total_hi_{pct}"]
    else:
        lo, hi, kind = entry[f"lo_{pct}"], entry[f"hi_{pct}"], "noise"
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), kind


def fill_band(ax, x, entry: dict, *, kind: str = "total", scale: float = 1.0, **style):
    """Shade the 90 % band of ``entry`` over ``x`` (values times ``scale``).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    x : array_like
        Abscissae of the band's points.
    entry : dict
        The band (:func:`band_edges`).
    kind : str
        ``total`` or ``noise``.
    scale : float
        Factor on the values (100 for strains in percent).
    **style
        Passed to ``fill_between``; a ``label`` may contain ``{kind}``.

    Returns
    -------
    matplotlib.collections.PolyCollection
    """
    lo, hi, kind = band_edges(entry, kind=kind)
    if "label" in style:
        style["label"] = style["label"].format(kind=band_name(entry, kind))
    return ax.fill_between(np.asarray(x, dtype=float), scale * lo, scale * hi, lw=0, **style)


PANELS = (
    ("log10_aT", "segment", r"$\Delta \log_{10} a_T$ [decades]", "(a) shift factors"),
    ("log10_E", "time", r"$\Delta \log_{10} E$ [decades]", "(b) master curve of the card"),
    ("storage_MPa", "temperature", "E' / median - 1 [%]", "(c) storage modulus"),
    ("tan_delta", "temperature", r"$\Delta$ tan $\delta$", "(d) loss factor"),
    ("log10_H", "tau", r"$\Delta \log_{10} H$ [decades]", "(e) cumulative spectrum H (eq. 6)"),
    ("E", "term", "E_i / median - 1 [%]", "(f) Prony terms"),
)


def _deviation(key, entry, bound):
    median = np.asarray(entry["median"], dtype=float)
    value = np.asarray(entry[bound], dtype=float)
    if key in ("storage_MPa", "E"):
        return 100.0 * (value / median - 1.0)
    return value - median


def fig_uncertainty(bands: dict, *, dataset_label: str = ""):
    """The bands of log10 a(T), E(t), E', tan d, the spectrum H(tau) and the card's
    terms, as deviations from their median (panels without bands in ``bands`` stay
    empty, e.g. H of bands made before it was banded).

    Parameters
    ----------
    bands : dict
        ``results/uncertainty/bands.json``.
    dataset_label : str
        Shown in the title, as plain text.

    Returns
    -------
    matplotlib.figure.Figure
    """
    levels = sorted(int(round(100 * level)) for level in bands["levels"])
    x_of = {
        "segment": (np.asarray(bands["temperature_C"]), "segment temperature [°C]"),
        "time": (np.asarray(bands["grid"]["log10_t"]), r"$\log_{10}\,t/a_T$ [s]"),
        "temperature": (np.asarray(bands["grid"]["temperatures_C"]), "temperature [°C]"),
        "tau": (np.asarray(bands["grid"]["log10_t"]), r"$\log_{10}\,\tau$ [s]"),
        "term": (np.arange(1, len(bands["E"]["median"]) + 1), "term i (tau descending)"),
    }
    fig, axes = plt.subplots(3, 2, figsize=(11, 10.5), constrained_layout=True)
    for ax, (key, axis, ylabel, title) in zip(axes.ravel(), PANELS, strict=True):
        if key not in bands:
            ax.set_axis_off()
            continue
        x, xlabel = x_of[axis]
        entry = bands[key]
        for pct, alpha in zip(levels[::-1], (0.25, 0.5, 0.75), strict=False):
            lo = _deviation(key, entry, f"lo_{pct}")
            hi = _deviation(key, entry, f"hi_{pct}")
            if axis in ("segment", "term"):
                ax.vlines(x, lo, hi, color="C0", alpha=alpha + 0.2, lw=3, label=f"{pct} %")
            else:
                ax.fill_between(x, lo, hi, color="C0", alpha=alpha, lw=0, label=f"{pct} %")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.legend(fontsize=8, title="band", title_fontsize=8)
    title = f"Bootstrap bands about their median, {bands['n_replicates']} replicates"
    fig.suptitle(f"{title} {dataset_label}".strip())
    return fig


def fig_strip_bands(bands: dict, *, dataset_label: str = ""):
    """Recovery curves of every strip case with their bootstrap bands (Figs. 4-6).

    Parameters
    ----------
    bands : dict
        ``results/uncertainty/strip_bands.json``.
    dataset_label : str
        Shown in the title, as plain text.

    Returns
    -------
    matplotlib.figure.Figure
    """
    levels = sorted(int(round(100 * level)) for level in bands["levels"])
    by_axis = {"temperature_C": [], "time_s": []}
    for case, entry in bands["cases"].items():
        by_axis[entry["curve_x_name"]].append(case)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    labels = {"temperature_C": "temperature [°C]", "time_s": "time after unloading [s]"}
    for ax, (axis, cases) in zip(axes, by_axis.items(), strict=True):
        for i, case in enumerate(cases):
            entry = bands["cases"][case]
            x = np.asarray(entry["curve_x"])
            colour = f"C{i}"
            for pct, alpha in zip(levels[::-1], (0.2, 0.4), strict=False):
                ax.fill_between(
                    x,
                    entry["curve_strain"][f"lo_{pct}"],
                    entry["curve_strain"][f"hi_{pct}"],
                    color=colour,
                    alpha=alpha,
                    lw=0,
                )
            ax.plot(x, entry["curve_strain"]["median"], color=colour, lw=1.0, label=case)
        ax.set_xlabel(labels[axis])
        ax.set_ylabel("strain")
        ax.legend(fontsize=8)
    axes[0].set_title("(a) free recovery on heating")
    axes[1].set_title("(b) multi-stage recovery")
    title = f"Strip recovery with bootstrap bands ({', '.join(f'{p} %' for p in levels)}), "
    fig.suptitle(f"{title}{bands['n_replicates']} replicates {dataset_label}".strip())
    return fig


def fig_tm_map(tables, *, level_keys=("T_recovery_10_C", "T_recovery_50_C", "T_recovery_90_C")):
    """T at 10/50/90 % recovery against the programming temperature, one line per heating
    rate (top row), and below each panel the 90 % bands about the card's value, where the
    table carries them: the total band (noise widened by the card's error against its
    references), light, and the noise band inside it. On the scale of the map (100 degC)
    bands of 0.05-2 degC would not be visible, hence the second row.

    Parameters
    ----------
    tables : list of DataFrame
        The map tables, one per heating rate (``tm_map_<rate>.csv``).
    level_keys : sequence of str
        The recovery-temperature columns, one panel each.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(level_keys)
    fig, axes = plt.subplots(
        2, n, figsize=(13, 7.0), sharex="col", height_ratios=(3, 2), constrained_layout=True
    )
    axes = np.asarray(axes).reshape(2, n)
    for ax, band_ax, key in zip(axes[0], axes[1], level_keys, strict=True):
        for i, table in enumerate(tables):
            rate = float(table["heating_rate_C_per_min"].iloc[0])
            x = table["programming_C"].to_numpy()
            value = table[key].to_numpy()
            for prefix, alpha in (("total_", 0.25), ("", 0.6)):
                if f"{key}_{prefix}lo_90" in table:
                    band_ax.fill_between(
                        x,
                        table[f"{key}_{prefix}lo_90"] - value,
                        table[f"{key}_{prefix}hi_90"] - value,
                        color=f"C{i}",
                        alpha=alpha,
                        lw=0,
                    )
            ax.plot(x, value, "o-", ms=3, color=f"C{i}", label=f"{rate:g} °C/min")
        ax.plot(x, x, "k:", lw=0.8, label="T = programming temperature")
        ax.set_ylabel(f"T at {key.split('_')[2]} % recovery [°C]")
        ax.legend(fontsize=7)
        band_ax.axhline(0.0, color="k", lw=0.6)
        band_ax.set_xlabel("programming temperature [°C]")
        band_ax.set_ylabel("90 % band - card [°C]")
    kinds = "90 % bootstrap interval"
    if any(f"{level_keys[0]}_total_lo_90" in table for table in tables):
        kinds = "90 %, light: total (noise + card error), dark: noise"
    fig.suptitle(f"Temperature-memory map (bands: {kinds})")
    return fig
