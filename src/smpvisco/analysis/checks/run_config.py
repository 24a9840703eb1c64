"""The configuration of one workflow run, checked and completed before the DAG is built.

:func:`prepare_config` is the Snakefile's one call: it checks the protocols (the package's
own schemas name the bad key, where a JSON-schema ``oneOf`` could only name the segment),
validates every key against ``workflow/schemas/config.schema.yaml`` (filling its
defaults), resolves the config's relative paths against the project so that
``snakemake --directory DIR`` runs a specimen into DIR, fills the defaults that depend on
other keys, checks the rules that tie keys together, and returns the :class:`RunPlan`:
which optional parts of the workflow this run builds. Every problem is one
:class:`~smpvisco.core.errors.InputError` line naming the key; nothing is written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from smpvisco.core.config_rules import check_config, complete_config, schema_error_line
from smpvisco.core.errors import InputError
from smpvisco.core.schema import filled_defaults
from smpvisco.mechanics.protocols import build_protocol, protocols_from_config

WORKFLOW_SCHEMA = Path("workflow") / "schemas" / "config.schema.yaml"
# config keys holding paths, relative to the working directory or else to the project
CONFIG_PATHS = (
    ("dataset", "path"),
    ("dataset", "temperature_sweep"),
    ("dataset", "shift_factors"),
    ("evaluation", "truth"),
    ("evaluation", "independent_shift_factors"),
    ("report", "tolerances"),
)


@dataclass(frozen=True)
class RunPlan:
    """Which optional parts of the workflow a run builds (the identification always runs).

    Attributes
    ----------
    strips, membrane, uncertainty : bool
        The ``stages`` switches: Figs. 4-6, Figs. 7-8, the bootstrap bands.
    truth : bool
        A truth file is configured (a virtual specimen): the truth comparison, the virtual
        experiments and the coverage study run.
    """

    strips: bool
    membrane: bool
    uncertainty: bool
    truth: bool

    @property
    def strip_bands(self) -> bool:
        """Bands on Figs. 4-6 and the temperature-memory map: uncertainty and strips."""
        return self.uncertainty and self.strips

    @property
    def membrane_bands(self) -> bool:
        """The opt-in membrane bands: uncertainty and membrane."""
        return self.uncertainty and self.membrane

    def runs(self, part: str) -> bool:
        """Whether the part named ``part`` (``identification``, a stage, ``truth``,
        ``strip_bands`` or ``membrane_bands``) is built by this run."""
        return part == "identification" or bool(getattr(self, part))


def project_path(path, project_dir) -> str:
    """A relative path that does not exist from the working directory, taken relative to
    the project when it exists there (``snakemake --directory DIR`` runs)."""
    if not path or Path(path).is_absolute() or Path(path).exists():
        return path
    candidate = Path(project_dir) / path
    return str(candidate) if candidate.exists() else path


def _check_protocols(config: dict) -> None:
    if "protocols" in config:
        protocols_from_config(config["protocols"])
    membrane = config.get("membrane")
    if isinstance(membrane, dict) and "protocol" in membrane:
        build_protocol("protocol", membrane["protocol"], "config.yaml:membrane")


def _validate_schema(config: dict, project_dir) -> None:
    try:
        validate(config, schema=str(Path(project_dir) / WORKFLOW_SCHEMA))
    except WorkflowError as error:
        # schema_error_line reads "config:<key>: <problem>"
        where, _, problem = schema_error_line(error).removeprefix("config:").partition(": ")
        raise InputError("config", problem, where=where) from None


def _fill_sections_of_parts_off(config: dict) -> None:
    """Every rule is defined in every run, so the sections its definition reads must exist
    even when its part is off: no protocols, and the membrane's defaults (check_config has
    made sure that a part which is on has its section)."""
    config.setdefault("protocols", {})
    config.setdefault("membrane", filled_defaults("membrane", "/$defs/membrane"))


def prepare_config(config: dict, project_dir) -> RunPlan:
    """Check, complete and resolve ``config`` in place; return what the run builds.

    Parameters
    ----------
    config : dict
        Snakemake's merged configuration (``config.yaml`` under any ``--configfile``).
    project_dir : str or Path
        The directory of the Snakefile.

    Returns
    -------
    RunPlan

    Raises
    ------
    InputError
        The first problem found, naming the key.
    """
    _check_protocols(config)
    _validate_schema(config, project_dir)
    for section, key in CONFIG_PATHS:
        if isinstance(config.get(section), dict) and config[section].get(key):
            config[section][key] = project_path(config[section][key], project_dir)
    check_config(complete_config(config))
    _fill_sections_of_parts_off(config)
    stages = config["stages"]
    return RunPlan(
        strips=bool(stages["strips"]),
        membrane=bool(stages["membrane"]),
        uncertainty=bool(stages["uncertainty"]),
        truth=bool(config["evaluation"]["truth"]),
    )
