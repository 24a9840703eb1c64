"""Bootstrap bands of the identification (``smpvisco.analysis.bootstrap``) as one figure.

The bands are narrow against the quantities themselves (a hundredth of a decade on E(t)),
so every panel shows them as deviations from the bootstrap median.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PANELS = (
    ("log10_aT", "segment", r"$\Delta \log_{10} a_T$ [decades]", "(a) shift factors"),
    ("log10_E", "time", r"$\Delta \log_{10} E$ [decades]", "(b) master curve of the card"),
    ("storage_MPa", "temperature", "E' / median - 1 [%]", "(c) storage modulus"),
    ("tan_delta", "temperature", r"$\Delta$ tan $\delta$", "(d) loss factor"),
)


def _deviation(key, entry, bound):
    median = np.asarray(entry["median"], dtype=float)
    value = np.asarray(entry[bound], dtype=float)
    if key == "storage_MPa":
        return 100.0 * (value / median - 1.0)
    return value - median


def fig_uncertainty(bands: dict, *, dataset_label: str = ""):
    """The bands of log10 a(T), E(t), E' and tan d, as deviations from their median.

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
    }
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), constrained_layout=True)
    for ax, (key, axis, ylabel, title) in zip(axes.ravel(), PANELS, strict=True):
        x, xlabel = x_of[axis]
        entry = bands[key]
        for pct, alpha in zip(levels[::-1], (0.25, 0.5, 0.75), strict=False):
            lo = _deviation(key, entry, f"lo_{pct}")
            hi = _deviation(key, entry, f"hi_{pct}")
            if axis == "segment":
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
