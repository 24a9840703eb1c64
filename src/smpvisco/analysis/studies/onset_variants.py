"""The protocol variants of the onset-sensitivity study (its table:
``smpvisco.analysis.studies.onset_sensitivity``): each changes one choice the paper leaves
open (the release duration, a hold after the programming ramps or before the release, a rest
after it).

Plain dictionaries, no FE code: the Snakefile reads ``VARIANTS`` and calls
``variant_section`` each time it is parsed (every ``snakemake`` start, a dry run too), so
this module imports nothing but ``copy``.
"""

from __future__ import annotations

import copy

# one change at a time against the default protocol; durations in s
VARIANTS = {
    "default": {},
    "release_6s": {"release_duration_s": 6.0},
    "release_600s": {"release_duration_s": 600.0},
    "hold_programming_300s": {"programming_hold_s": 300.0},
    "hold_fixing_300s": {"fixing_hold_s": 300.0},
    "hold_fixing_3000s": {"fixing_hold_s": 3000.0},
    "rest_after_release_3000s": {"rest_after_release_s": 3000.0},
}


def _hold(name: str, duration_s: float, control: str = "strain") -> dict:
    return {"name": f"hold_{name}", "kind": "hold", "control": control, "duration_s": duration_s}


def variant_section(
    section: dict,
    *,
    release_duration_s: float | None = None,
    programming_hold_s: float | None = None,
    fixing_hold_s: float | None = None,
    rest_after_release_s: float | None = None,
) -> dict:
    """The ``membrane:`` section with one protocol choice changed.

    Parameters
    ----------
    section : dict
        The validated ``membrane:`` config section (not modified).
    release_duration_s : float, optional
        Duration of every ``release`` segment.
    programming_hold_s : float, optional
        A hold at constant strain after every strain ramp (the programming steps).
    fixing_hold_s : float, optional
        A hold at constant strain right before every ``release`` segment.
    rest_after_release_s : float, optional
        A hold at zero force right after every ``release`` segment.

    Returns
    -------
    dict
        A deep copy with the protocol's segments changed.
    """
    out = copy.deepcopy(section)
    segments = []
    for segment in out["protocol"]["segments"]:
        name = segment.get("name", segment["kind"])
        if segment["kind"] == "release":
            if fixing_hold_s is not None:
                segments.append(_hold(f"before_{name}", fixing_hold_s))
            if release_duration_s is not None:
                segment["duration_s"] = release_duration_s
        segments.append(segment)
        if segment["kind"] == "release" and rest_after_release_s is not None:
            segments.append(_hold(f"after_{name}", rest_after_release_s, control="force"))
        if segment["kind"] == "strain_ramp" and programming_hold_s is not None:
            segments.append(_hold(name, programming_hold_s))
    out["protocol"]["segments"] = segments
    return out
