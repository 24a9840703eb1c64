"""The DMA sweep step: E', E'', tan d of the card against temperature (eq. 11)."""

from __future__ import annotations

from smpvisco.identification import dma
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.steps.results import SweepResult


def sweep(series: PronySeries, temperatures, section: dict, measured=None) -> SweepResult:
    """The DMA temperature sweep of the card (``dma`` section), discrete and cell-averaged,
    over ``dma.T_min..T_max`` or the span of ``temperatures`` (the shift factors'); with a
    ``measured`` sweep (DataFrame) its comparison."""
    T_min, T_max = dma.temperature_range(section, temperatures)
    grid = (section["frequency_hz"], T_min, T_max, section["dT"])
    discrete = dma.sweep(series, *grid)
    smoothed = dma.sweep(series, *grid, cell_average=True)
    frame = discrete.join(smoothed.drop(columns="temperature_C").add_suffix("_cell_averaged"))
    chosen = smoothed if section["cell_average"] else discrete
    options = {
        "fraction": section["transition_fraction"],
        "min_prominence": section["min_prominence"],
    }
    metrics = {
        "T_min": T_min,
        "T_max": T_max,
        "transition": dma.transition_metrics(chosen, **options),
        "transition_discrete": dma.transition_metrics(discrete, **options),
    }
    if measured is not None:
        metrics["versus_measured"] = dma.compare_to_measured(chosen, measured)
        metrics["versus_measured_discrete"] = dma.compare_to_measured(discrete, measured)
        for key in ("versus_measured", "versus_measured_discrete"):
            m = metrics[key]
            m["tan_delta_peak_difference_C"] = (
                m["predicted_tan_delta_peak_C"] - m["measured_tan_delta_peak_C"]
            )
    return SweepResult(frame, metrics)
