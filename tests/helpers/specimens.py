"""Settings of the virtual specimens that several test files share."""

from __future__ import annotations

# The spreads of an ensemble of truths, those config.yaml ships
# (uncertainty.coverage.truth_perturbation), written out so that a change of the shipped
# setting does not change what these tests draw.
PERTURBATION = {
    "seed": 2015,
    "centre_sd_decades": 0.5,
    "width_log_sd": 0.1,
    "weight_log_sd": 0.2,
    "E_inf_log_sd": 0.1,
    "shift_relative_sd": 0.05,
}
