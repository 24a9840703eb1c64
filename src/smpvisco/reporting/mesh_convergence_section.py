"""The report's subsection on the mesh convergence of claim 8, shown when the opt-in study
(``snakemake mesh_convergence``) has been run: the table per mesh, the observed orders (or
why there are none, with the bound that stands in) and whether the default mesh is within
the tolerance of the finest."""

from __future__ import annotations

import math

from smpvisco.reporting import html

COLUMNS = [
    "mesh",
    "hexahedra",
    "layers",
    "onset_C",
    "most_open_C",
    "most_closed_C",
    "complete_C",
    "aspect_open",
    "aspect_closed",
    "max_abs_dT_C",
    "within_tolerance",
]


def _order_rows(summary: dict) -> list[dict]:
    rows = []
    for key, entry in summary.get("orders", {}).items():
        order = entry.get("order")
        rows.append(
            {
                "quantity": key,
                "values (coarse, medium, fine)": ", ".join(f"{v:.4g}" for v in entry["values"]),
                "observed order": (
                    f"{order:.2f}"
                    if order is not None and math.isfinite(order)
                    else "not observable"
                ),
                "why": entry.get("reason"),
                "bound max |T_fine - T_mesh|": entry.get("max_abs_diff_from_finest"),
            }
        )
    return rows


def _verdict(summary: dict) -> str:
    default = summary.get("default_mesh")
    tol = summary.get("tolerance_C")
    if default is None:
        return f"The workflow's default mesh is not among the study meshes (tolerance {tol} °C)."
    inside = summary.get("default_within_tolerance")
    return (
        f"Default mesh {default}: claim temperatures "
        f"{'within' if inside else 'NOT within'} {tol} °C of the finest mesh "
        f"({summary.get('reference')}). Temperatures are read on heating increments of "
        f"{summary.get('resolution_C')} °C (onset and completion interpolated linearly, most "
        "open and most closed at an increment)."
    )


def mesh_convergence_sections(metrics: dict, figures: dict) -> list[tuple[str, str]]:
    """The report section of the mesh-convergence study, or none when it was not run.

    Parameters
    ----------
    metrics : dict
        The report's metrics; the study's summary.json under ``mesh_convergence``.
    figures : dict
        The report's extra figures; the study's figure under ``mesh_convergence``.

    Returns
    -------
    list of (title, html) tuples
        One section, or an empty list.
    """
    summary = metrics.get("mesh_convergence")
    if not summary:
        return []
    body = html.note(
        "Opt-in study (snakemake mesh_convergence), not part of this run: its artifacts are "
        "not in this run's manifest; results/provenance/membrane_convergence.json records it."
    )
    body += f"<p>{html.escape(_verdict(summary))}</p>"
    body += html.table(summary.get("table", []), COLUMNS)
    body += html.table(_order_rows(summary))
    thickness = summary.get("thickness") or []
    if thickness:
        body += html.table(thickness)
    if figures.get("mesh_convergence"):
        body += html.figure(
            figures["mesh_convergence"], "Claim-8 temperatures and aspect ratios per mesh"
        )
    return [("Membrane: mesh convergence of claim 8", body)]
