"""Rules that tie several configuration keys together, checked before any job runs.

The JSON schema checks each key on its own (type, range); these rules need two keys, or a
key and the file system.  Each broken rule raises :class:`smpvisco.core.errors.InputError`
naming the key.
"""

from __future__ import annotations

import re
from pathlib import Path

from smpvisco.core.errors import InputError


def _check_paths(config: dict, source: str) -> None:
    dataset = config["dataset"]
    path = Path(dataset["path"])
    if not path.exists():
        raise InputError(source, f"no such file or folder {str(path)!r}", where="dataset.path")
    fmt = dataset["format"]
    if fmt in ("long", "master_curve") and not path.is_file():
        raise InputError(
            source, f"format {fmt!r} needs one table, {str(path)!r} is a folder", "dataset.path"
        )
    if fmt == "segments" and not path.is_dir():
        raise InputError(
            source, f"format 'segments' needs a folder, {str(path)!r} is a file", "dataset.path"
        )
    if fmt in ("segments", "frequency") and path.is_dir():
        if not any(p.is_file() for p in path.glob(dataset.get("pattern", "*.csv"))):
            raise InputError(
                source,
                f"no files matching {dataset.get('pattern', '*.csv')!r} in {str(path)!r}",
                where="dataset.pattern",
            )
    for key, value in (
        ("dataset.temperature_sweep", dataset.get("temperature_sweep")),
        ("dataset.shift_factors", dataset.get("shift_factors")),
        ("evaluation.truth", (config.get("evaluation") or {}).get("truth")),
    ):
        _check_input_file(source, key, value)


def _check_input_file(source: str, key: str, value) -> None:
    """An input file named by ``key``: absent or a folder is refused naming the key (before
    the DAG, where Snakemake would name only the missing path)."""
    if not value:
        return
    if Path(value).is_dir():
        raise InputError(source, f"{str(value)!r} is a folder, not a file", where=key)
    if not Path(value).is_file():
        raise InputError(source, f"no such file {str(value)!r}", where=key)


def _check_dma(config: dict, source: str) -> None:
    dma = config.get("dma") or {}
    if dma.get("T_min") is not None and dma.get("T_max") is not None:
        if not dma["T_min"] < dma["T_max"]:
            raise InputError(
                source,
                f"dma.T_min = {dma['T_min']} must be below dma.T_max = {dma['T_max']}",
                where="dma.T_min",
            )
        if "dT" in dma and dma["dT"] > dma["T_max"] - dma["T_min"]:
            raise InputError(
                source,
                f"dma.dT = {dma['dT']} is larger than the sweep range "
                f"{dma['T_min']}..{dma['T_max']} degC",
                where="dma.dT",
            )


def check_config(config: dict, source: str = "config") -> None:
    """Raise InputError for the first broken cross-key rule of a schema-valid config.

    Parameters
    ----------
    config : dict
        The merged configuration, already validated against the schema.
    source : str
        Name of the configuration in messages.
    """
    _check_paths(config, source)
    _check_dma(config, source)
    _check_stages(config, source)


def _check_stages(config: dict, source: str) -> None:
    stages = config.get("stages") or {}
    if stages.get("strips") and not config.get("protocols"):
        raise InputError(
            source,
            "stages.strips is on but no protocols are configured (the strip protocols of "
            "config.yaml are the paper's Nafion experiments; define yours or switch it off)",
            where="stages.strips",
        )
    if stages.get("membrane") and not (config.get("membrane") or {}).get("protocol"):
        raise InputError(
            source,
            "stages.membrane is on but membrane.protocol is not configured",
            where="stages.membrane",
        )


def complete_config(config: dict) -> dict:
    """Fill the defaults that depend on other keys, in place, after schema validation: no
    paper layer (``paper`` absent or null) is ``{}``; ``report.configuration`` null is the
    dataset's name (it selects the tolerance checks that apply to this run).

    Parameters
    ----------
    config : dict
        The merged configuration, already validated against the schema.

    Returns
    -------
    dict
        ``config`` itself.
    """
    if not config.get("paper"):
        config["paper"] = {}
    report = config.setdefault("report", {})
    if not report.get("configuration"):
        report["configuration"] = config["dataset"]["name"]
    return config


def has_paper_layer(config: dict) -> bool:
    """True when the config carries any value of the paper (``paper:`` with a non-null
    value): only then are the paper's claims judged and its curves drawn.

    Parameters
    ----------
    config : dict
        The configuration.

    Returns
    -------
    bool
    """
    return any(value is not None for value in (config.get("paper") or {}).values())


def schema_error_line(error, source: str = "config") -> str:
    """One line ``config:<key>: <problem>`` for a schema validation failure.

    Snakemake's ``validate`` wraps the ``jsonschema`` error in a ``WorkflowError`` whose
    own text is only "Error validating config file."; the key and the problem are in the
    wrapped error.

    Parameters
    ----------
    error : Exception
        What ``snakemake.utils.validate`` raised.
    source : str
        Name of the configuration in the line.

    Returns
    -------
    str
    """
    text = str(error.args[0]) if getattr(error, "args", None) else str(error)
    problem = re.search(r"ValidationError: (.*)", text)
    instance = re.search(r"On instance((?:\[[^\]]*\])*)", text)
    if problem is None:
        return f"{source}: {text.splitlines()[0] if text else error!r}"
    keys = re.findall(r"\[([^\]]*)\]", instance.group(1)) if instance else []
    key = ".".join(k.strip("'\"") for k in keys) or "(top level)"
    message = problem.group(1)
    if len(message) > 200:
        message = message[:200] + "..."
    return f"{source}:{key}: {message}"
