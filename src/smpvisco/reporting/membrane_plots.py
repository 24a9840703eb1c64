"""Figures of the membrane (paper Figs. 7 and 8) from a CellMesh and saved snapshots.

Functions return matplotlib Figures; file I/O stays with the caller. ``read_snapshots``
reads the XDMF time series and snapshots.csv that ``fe.output`` writes.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

from smpvisco.fe.holes import hole_outlines  # noqa: E402
from smpvisco.mechanics.protocols import Protocol  # noqa: E402


def read_snapshots(xdmf_path, snapshots_csv) -> list[dict]:
    """The saved membrane states from the written artifacts.

    Parameters
    ----------
    xdmf_path : str or Path
        ``membrane.xdmf`` (with its .h5 next to it).
    snapshots_csv : str or Path
        ``snapshots.csv``: step, temperature and label of each saved state.

    Returns
    -------
    list of dict
        ``{time_s, temperature_C, label, step, displacement (n_nodes, 3)}`` per saved state.
    """
    import meshio
    import pandas as pd

    table = pd.read_csv(snapshots_csv)
    out = []
    with meshio.xdmf.TimeSeriesReader(str(xdmf_path)) as reader:
        reader.read_points_cells()
        for k in range(reader.num_steps):
            t, point_data, _ = reader.read_data(k)
            row = table.iloc[k]
            out.append(
                {
                    "time_s": float(t),
                    "temperature_C": float(row["temperature_C"]),
                    "label": str(row["label"]),
                    "step": int(row["step"]),
                    "displacement": np.asarray(point_data["displacement"]),
                }
            )
    return out


def fig8_marks(protocol: Protocol, recovery_segment: str, snapshots_C) -> tuple[list, list]:
    """What Fig. 8 shows, read from the membrane protocol.

    Parameters
    ----------
    protocol : Protocol
        The membrane protocol (``membrane.protocol`` of config.yaml, built).
    recovery_segment : str
        Name of the heating segment on which the holes recover.
    snapshots_C : sequence of float
        Recovery temperatures requested between its start and end.

    Returns
    -------
    programming : list of str
        The strain ramps and releases before the recovery: one panel at the end of each.
    temperatures_C : list of float
        The recovery segment's start temperature, ``snapshots_C``, and its end temperature.
    """
    T = protocol.initial_temperature_C
    programming = []
    for segment in protocol.segments:
        if segment.name == recovery_segment:
            end = segment.temperature_target_C
            return programming, [T, *map(float, snapshots_C), T if end is None else end]
        if segment.kind in ("strain_ramp", "release"):
            programming.append(segment.name)
        if segment.temperature_target_C is not None:
            T = segment.temperature_target_C
    raise ValueError(f"protocol {protocol.name!r} has no segment {recovery_segment!r}")


def select_fig8_snapshots(
    snapshots: list[dict], programming_segments, recovery_segment: str, temperatures_C
) -> list[dict]:
    """The ends of the programming segments, then the recovery snapshots nearest to each
    requested temperature (the stepping hits them exactly when they were breakpoints).

    Parameters
    ----------
    snapshots : list of dict
        From :func:`read_snapshots`.
    programming_segments : sequence of str
        Segments whose end state is shown (see :func:`fig8_marks`).
    recovery_segment : str
        The heating segment.
    temperatures_C : sequence of float
        Recovery temperatures to show; one farther than 1 degC from every snapshot is skipped.

    Returns
    -------
    list of dict
        The chosen snapshots, in panel order.
    """
    chosen = [s for name in programming_segments for s in snapshots if s["label"] == name]
    heating = [s for s in snapshots if s["label"].split("@")[0] == recovery_segment]
    heating = heating or []
    for T in temperatures_C:
        if heating:
            best = min(heating, key=lambda s: abs(s["temperature_C"] - T))
            if abs(best["temperature_C"] - T) < 1.0 and best not in chosen:
                chosen.append(best)
    return chosen


def _mid_plane(cell, displacement):
    """In-plane mid-thickness node positions (n2d, 2) and the quads of the bottom layer."""
    layers = cell.geometry.layers
    n2d = cell.n_nodes // (layers + 1)
    x = cell.points + displacement
    mid = 0.5 * (x[:n2d, :2] + x[layers * n2d :, :2])
    quads = cell.cells_vtk()[:, :4]
    quads = quads[np.all(quads < n2d, axis=1)]
    return mid, quads


def _draw_cell(ax, cell, displacement, tiles=3, colour="0.55"):
    mid, quads = _mid_plane(cell, displacement)
    L = cell.size
    outlines = hole_outlines(cell, displacement)
    polys = []
    for i in range(tiles):
        for j in range(tiles):
            shift = np.array([i * L, j * L])
            polys.append(mid[quads] + shift)
            for k in range(outlines.shape[0]):
                loop = np.vstack([outlines[k], outlines[k][:1]]) + shift
                ax.plot(loop[:, 0], loop[:, 1], "k-", lw=0.6)
    ax.add_collection(
        PolyCollection(np.concatenate(polys), facecolors=colour, edgecolors=colour, linewidths=0.3)
    )
    # the outer rim of the tiling is wavy (periodic faces deform): show the interior
    margin = 0.1 * L if tiles > 1 else -0.05 * L
    ax.set_xlim(margin, tiles * L - margin)
    ax.set_ylim(margin, tiles * L - margin)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def fig7_unit_cell(cell, tiles: int = 3):
    """Paper Fig. 7: (a) membrane with a periodic array of holes and the unit cell; (b) the
    FE mesh.

    Parameters
    ----------
    cell : CellMesh
        The unit cell (``smpvisco.fe.mesh.build_unit_cell``).
    tiles : int
        Cells per side in panel (a).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 5.2), constrained_layout=True)
    _draw_cell(ax_a, cell, np.zeros_like(cell.points), tiles=tiles)
    L = cell.size
    o = L if tiles >= 3 else 0.0  # outline the middle tile, clear of the cropped rim
    ax_a.plot([o, o + L, o + L, o, o], [o, o, o + L, o + L, o], "r-", lw=1.8, label="unit cell")
    corners = [(o, o), (o + L, o), (o + L, o + L), (o, o + L)]
    for name, (x, y) in zip("ABCD", corners, strict=True):
        ax_a.annotate(name, (x, y), color="r", xytext=(4, 4), textcoords="offset points")
    ax_a.legend(loc="upper right", fontsize=8)
    g = cell.geometry
    ax_a.set_title(f"(a) membrane: r/p = {g.radius_over_pitch:g}, t/p = {g.thickness_over_pitch:g}")

    x, quads = _mid_plane(cell, np.zeros_like(cell.points))
    ax_b.add_collection(PolyCollection(x[quads], facecolors="0.85", edgecolors="k", linewidths=0.4))
    centre = cell.hole_centres[0]
    ax_b.annotate(
        f"hole 0: {100 * g.ellipticity:.2f} % elliptical",
        centre,
        ha="center",
        va="center",
        fontsize=8,
    )
    ax_b.set_xlim(0, L)
    ax_b.set_ylim(0, L)
    ax_b.set_aspect("equal")
    ax_b.set_xlabel("x / pitch")
    ax_b.set_ylabel("y / pitch")
    ax_b.set_title(
        f"(b) unit-cell mesh: {cell.n_elements} hexahedra, {g.layers} layer(s) "
        f"through t = {g.thickness:g}"
    )
    return fig


def fig8_pattern_transformation(
    cell,
    snapshots: list[dict],
    recovery_curve=None,
    metrics=None,
    paper_sequence=None,
    tiles: int = 3,
):
    """Paper Fig. 8: deformed mid-thickness pattern (tiled) at each snapshot and the mean
    hole aspect ratio against temperature on heating.

    Parameters
    ----------
    cell : CellMesh
        The unit cell.
    snapshots : list of dict
        From :func:`select_fig8_snapshots`.
    recovery_curve : tuple of arrays, optional
        (T, mean aspect ratio) on heating (``smpvisco.fe.holes.aspect_heating_curve``).
    metrics : dict, optional
        The ``recovery`` block of the membrane metrics (``fe.holes.recovery_sequence``).
    paper_sequence : sequence of float, optional
        The paper's (onset, most open, most closed, complete) temperatures.
    tiles : int
        Cells per side in each panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(snapshots)
    cols = min(n, 6)
    rows = int(np.ceil(n / cols)) + (1 if recovery_curve is not None else 0)
    fig = plt.figure(figsize=(2.4 * cols, 2.6 * rows), constrained_layout=True)
    gs = fig.add_gridspec(rows, cols)
    for k, snap in enumerate(snapshots):
        ax = fig.add_subplot(gs[k // cols, k % cols])
        _draw_cell(ax, cell, snap["displacement"], tiles=tiles)
        ax.set_title(f"{snap['label']}\n{snap['temperature_C']:.0f} °C", fontsize=8)
    if recovery_curve is not None:
        ax = fig.add_subplot(gs[rows - 1, :])
        T, ar = recovery_curve
        ax.plot(T, ar, "k.-", ms=3, label="FE: mean hole aspect ratio (heating, 1 °C/min)")
        names = ("onset_C", "most_open_C", "most_closed_C", "complete_C")
        if metrics:
            for key, c in zip(names, ("C0", "C1", "C2", "C3"), strict=True):
                value = metrics.get(key, np.nan)
                if np.isfinite(value):
                    ax.axvline(value, color=c, lw=1.2, label=f"FE {key[:-2]}: {value:.0f} °C")
        if paper_sequence is not None:
            for value, c in zip(paper_sequence, ("C0", "C1", "C2", "C3"), strict=True):
                ax.axvline(value, color=c, lw=1.0, ls=":")
            ax.plot([], [], "k:", label="paper: " + ", ".join(f"{v:g}" for v in paper_sequence))
        ax.set_xlabel("temperature [°C]")
        ax.set_ylabel("aspect ratio")
        ax.legend(fontsize=7, ncol=3)
    return fig


def mesh_convergence_figure(rows: list[dict], summary: dict, paper_sequence=None):
    """Claim-8 temperatures and hole aspect ratios per mesh of the convergence study.

    Parameters
    ----------
    rows : list of dict
        ``smpvisco.analysis.studies.mesh_convergence.convergence_table`` rows.
    summary : dict
        ``convergence_summary`` (tolerance, reference mesh, resolution).
    paper_sequence : sequence of float, optional
        The paper's (onset, most open, most closed, complete) temperatures.

    Returns
    -------
    matplotlib.figure.Figure
        (a) each temperature minus the finest mesh's against the number of hexahedra, one
        layer as lines and more layers as open markers, with the tolerance band; (b) the
        aspect ratios at the most open and the most closed state.
    """
    keys = ("onset_C", "most_open_C", "most_closed_C", "complete_C")
    colours = ("C0", "C1", "C2", "C3")
    fig, (ax_t, ax_a) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    one = [r for r in rows if r["layers"] == 1]
    more = [r for r in rows if r["layers"] > 1]
    reference = next(r for r in rows if r["mesh"] == summary["reference"])
    for key, c in zip(keys, colours, strict=True):
        label = f"{key[:-2]} ({reference[key]:.1f} °C on {reference['mesh']})"
        if paper_sequence is not None:
            label += f", paper {paper_sequence[keys.index(key)]:g}"
        ax_t.plot(
            [r["hexahedra"] for r in one], [r[f"d_{key}"] for r in one], "o-", color=c, label=label
        )
        ax_t.plot(
            [r["hexahedra"] for r in more], [r[f"d_{key}"] for r in more], "s", mfc="none", color=c
        )
    tol = summary["tolerance_C"]
    ax_t.axhspan(-tol, tol, color="0.9", zorder=0, label=f"±{tol:g} °C")
    ax_t.plot([], [], "ks", mfc="none", label="two layers")
    ax_t.set_xscale("log", base=2)
    ax_t.set_xlabel("hexahedra")
    ax_t.set_ylabel(f"T - T({reference['mesh']}) [°C]")
    ax_t.set_title(f"(a) claim-8 temperatures (increments {summary['resolution_C']:g} °C)")
    ax_t.legend(fontsize=7)
    for key, marker in (("aspect_open", "o"), ("aspect_closed", "^")):
        ax_a.plot(
            [r["hexahedra"] for r in one],
            [r[key] for r in one],
            marker + "-",
            color="k",
            label=key.replace("_", " "),
        )
        ax_a.plot(
            [r["hexahedra"] for r in more], [r[key] for r in more], marker, mfc="none", color="k"
        )
    ax_a.set_xscale("log", base=2)
    ax_a.set_xlabel("hexahedra")
    ax_a.set_ylabel("mean hole aspect ratio")
    ax_a.set_title("(b) most open and most closed (open markers: two layers)", fontsize=10)
    ax_a.legend(fontsize=7)
    return fig
