"""Which protocol cases play which part in claims 4-7 and Figs. 4-6 (``recovery:`` of the
config), checked against the protocols so that a typo names its key."""

from __future__ import annotations

from dataclasses import dataclass

from smpvisco.core.errors import InputError
from smpvisco.mechanics.protocols import protocols_from_config


@dataclass(frozen=True)
class CaseGroups:
    """Which protocol cases play which part in claims 4-7 and Figs. 4-6."""

    protocols: dict  # case name -> Protocol
    groups: dict  # "all" | "tme" | "dual" | "multi_stage" | "n_study" -> [case names]
    programming: dict  # temperature-memory case -> its programming temperature
    dual_pairs: dict  # dual case -> [T1, T2]


NO_CASES = CaseGroups(
    protocols={},
    groups={group: [] for group in ("all", "tme", "dual", "multi_stage", "n_study")},
    programming={},
    dual_pairs={},
)
"""The case groups of a run without strip protocols."""


def case_groups(protocols_section: dict, recovery_section: dict) -> CaseGroups:
    """The case groups of the ``recovery.claims`` settings, checked against the protocols."""
    protocols = protocols_from_config(protocols_section)
    claims = recovery_section["claims"]
    cases = list(protocols)

    def family(name):
        return [c for c, p in protocols.items() if p.family == name]

    groups = {
        "all": cases,
        "tme": family(claims["temperature_memory_family"]),
        "dual": family(claims["dual_family"]),
        "multi_stage": [claims["multi_stage_case"]],
    }
    groups["n_study"] = recovery_section["n_study"]["cases"] or groups["tme"]
    named = {
        "recovery.claims.multi_stage_case": groups["multi_stage"],
        "recovery.n_study.cases": groups["n_study"],
        "recovery.dual_separation": recovery_section["dual_separation"],
        "recovery.dual_merge": recovery_section["dual_merge"],
    }
    for key, names in named.items():
        unknown = sorted(set(names) - set(cases))
        if unknown:
            raise InputError(
                "config.yaml", f"unknown protocol cases {unknown} (cases: {cases})", key
            )
    for key, group in (("temperature_memory_family", "tme"), ("dual_family", "dual")):
        if not groups[group]:
            raise InputError(
                "config.yaml", f"no protocol of family {claims[key]!r}", f"recovery.claims.{key}"
            )
    return CaseGroups(
        protocols=protocols,
        groups=groups,
        programming={
            c: protocols[c].parameters[claims["programming_parameter"]] for c in groups["tme"]
        },
        dual_pairs={
            c: [protocols[c].parameters[k] for k in claims["dual_parameters"]]
            for c in groups["dual"]
        },
    )
