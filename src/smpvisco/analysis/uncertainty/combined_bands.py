"""The bands of one identification, in the order they are built on each other.

1. the percentile bands of the bootstrap replicates (the noise band,
   :mod:`~smpvisco.analysis.uncertainty.percentile_bands`);
2. widened by the card's deterministic errors, discretisation and model form (the total
   band, :mod:`~smpvisco.analysis.uncertainty.total_bands`);
3. widened in quadrature by the shift law's model-form error where the shift step measured
   one (:mod:`~smpvisco.analysis.uncertainty.shift_law_bands`);
4. widened by the superposition's error where the shift step fitted two relaxation
   processes beside the single master curve
   (:mod:`~smpvisco.analysis.uncertainty.superposition_bands`).

The workflow's bands (``scripts/uncertainty_bands.py``) and each coverage realisation
(:mod:`~smpvisco.analysis.uncertainty.coverage_realisations`) are built here, so that the
coverage study judges the bands the report shows.
"""

from __future__ import annotations

from smpvisco.analysis.uncertainty.percentile_bands import bands
from smpvisco.analysis.uncertainty.replicate_predictions import PredictionGrid
from smpvisco.analysis.uncertainty.shift_law_bands import with_shift_law_bands
from smpvisco.analysis.uncertainty.superposition_bands import with_superposition_bands
from smpvisco.analysis.uncertainty.total_bands import with_total_bands


def combined_bands(
    replicates: list[dict], levels, card_errors: dict, card, shift_fit: dict, grid: PredictionGrid
) -> dict:
    """Noise, total and shift-law bands of ``replicates`` (module docstring).

    Parameters
    ----------
    replicates : list of dict
        The replicates' predictions on ``grid``, with their sweeps.
    levels : sequence of float
        Band levels.
    card_errors : dict
        :meth:`~smpvisco.analysis.uncertainty.card_references.ReferenceCards.errors` of
        the data's card: ``discretisation`` and, where the route has one, ``model_form``.
    card : PronySeries
        The data's card (its shift law gives the sensitivities of the sweep).
    shift_fit : dict
        The shift step's ``shift_fit`` (``model_form``: the law's record; ``two_process``:
        the two hypotheses; without them steps 3 and 4 change nothing).
    grid : PredictionGrid
    """
    result = bands(replicates, levels=levels)
    result = with_total_bands(result, card_errors["discretisation"], card_errors.get("model_form"))
    result = with_shift_law_bands(result, card, shift_fit, grid)
    return with_superposition_bands(result, shift_fit, grid)
