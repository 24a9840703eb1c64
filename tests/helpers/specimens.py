"""Settings of the virtual specimens that several test files share."""

from __future__ import annotations

from pathlib import Path

import yaml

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


def truth_variant(source: Path, folder: Path, edit) -> Path:
    """A copy of the truth file ``source`` in ``folder`` with ``edit(raw)`` applied to its
    parsed YAML: a bad file made from a good one."""
    raw = yaml.safe_load(Path(source).read_text())
    edit(raw)
    path = Path(folder) / "variant.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path
