"""Artifacts of a membrane run: XDMF time series, per-step and per-hole CSV tables.

- ``<name>.xdmf`` + ``<name>.h5`` (``meshio.xdmf.TimeSeriesWriter``): per saved step the
  point data ``displacement`` (total u = H X + w) and ``temperature``, the cell data
  ``pressure`` (element pressure p(theta_e), MPa) and ``dilatation`` (theta_e);
- ``steps.csv``: per accepted step time, temperature, strain, Newton iterations, first and
  last residual norm (and the whole history), cut-backs, negative eigenvalues of the
  tangent, branch switches, mean hole aspect ratio;
- ``holes.csv``: per accepted step and hole: aspect ratio, orientation, area ratio;
- ``snapshots.csv``: step, time, temperature and label of every saved XDMF step.
Everything is written under temporary names and renamed when complete.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.io import atomic_write_csv


def steps_frame(run) -> pd.DataFrame:
    return pd.DataFrame(run.steps)


HOLE_COLUMNS = [
    "step",
    "segment",
    "time_s",
    "temperature_C",
    "hole",
    "aspect_ratio",
    "orientation_deg",
    "area_ratio",
]


def holes_frame(run) -> pd.DataFrame:
    return pd.DataFrame(run.holes, columns=HOLE_COLUMNS)


def snapshots_frame(run) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {"step": s.step, "time_s": s.time_s, "temperature_C": s.temperature_C, "label": s.label}
            for s in run.snapshots
        ]
    )


def write_time_series(cell, snapshots, path) -> None:
    """XDMF/HDF5 time series of the snapshots; ``path`` ends in .xdmf (the .h5 goes next
    to it). meshio puts the .h5 file in the working directory, so both are written in a
    private temporary directory and moved into place together."""
    import meshio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent))
    cwd = os.getcwd()
    try:
        os.chdir(tmp)
        cells = [("hexahedron", cell.cells_vtk())]
        with meshio.xdmf.TimeSeriesWriter(path.name) as writer:
            writer.write_points_cells(cell.points, cells)
            for snap in snapshots:
                writer.write_data(
                    snap.time_s,
                    point_data={
                        "displacement": np.asarray(snap.displacement),
                        "temperature": np.full(cell.n_nodes, snap.temperature_C),
                    },
                    cell_data={
                        "pressure": [np.asarray(snap.pressure)],
                        "dilatation": [np.asarray(snap.theta)],
                    },
                )
        os.chdir(cwd)
        h5 = path.with_suffix(".h5")
        os.replace(tmp / h5.name, h5)
        os.replace(tmp / path.name, path)
    finally:
        os.chdir(cwd)
        shutil.rmtree(tmp, ignore_errors=True)


def write_run(run, out_dir, name: str = "membrane") -> dict:
    """Write all tables and the time series of ``run`` into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "steps": out / "steps.csv",
        "holes": out / "holes.csv",
        "snapshots": out / "snapshots.csv",
        "xdmf": out / f"{name}.xdmf",
    }
    atomic_write_csv(paths["steps"], steps_frame(run))
    atomic_write_csv(paths["holes"], holes_frame(run))
    atomic_write_csv(paths["snapshots"], snapshots_frame(run))
    write_time_series(run.problem.cell, run.snapshots, paths["xdmf"])
    return paths
