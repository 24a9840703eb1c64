"""Small option dataclasses built from config mappings, refusing unknown keys by name."""

from __future__ import annotations


def options_from_mapping(cls, mapping, what: str):
    """``cls(**mapping)`` for a dataclass ``cls``; an unknown key raises ValueError naming it.

    A typo in config.yaml (``max_strain_incremnt``) must stop the run, not fall back to a
    default silently.

    Parameters
    ----------
    cls : type
        A dataclass.
    mapping : dict or None
        Field values; None or empty gives the defaults.
    what : str
        What the options are, for the error message ("solver options").

    Returns
    -------
    object
        ``cls`` instance.
    """
    values = dict(mapping or {})
    unknown = set(values) - set(cls.__dataclass_fields__)
    if unknown:
        raise ValueError(f"unknown {what} {sorted(unknown)}")
    return cls(**values)
