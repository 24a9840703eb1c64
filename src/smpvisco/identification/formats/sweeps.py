"""Isothermal frequency sweeps as input (``dataset.format: frequency``).

Each file (CSV, ``.xlsx``, ``.xls``; see :mod:`smpvisco.identification.formats.role_table`)
holds one isothermal sweep or many (a long table with a ``segment`` or ``temperature``
column). Columns by role: ``frequency`` (Hz or rad/s), ``storage`` and ``loss``, or
``complex`` (|E*|) and ``tan_delta``, or ``storage`` and ``tan_delta``; ``temperature`` as
a column or as ``# temperature [degC]: ...`` metadata. Rows are grouped into sweeps by
``segment`` if present, else by temperature (readings within ``temperature_tolerance_C``
of each other form one sweep).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.domain import check_frequency
from smpvisco.identification.formats.role_table import Table, find_column, numeric, read_table

SWEEP_COLUMNS = ("segment", "temperature_C", "omega_rad_s", "storage_MPa", "loss_MPa")


def storage_and_loss(table, columns=None, units=None) -> tuple[np.ndarray, np.ndarray]:
    """E' and E'' (MPa) from storage + loss, complex + tan d, or storage + tan d columns.

    Parameters
    ----------
    table : Table
        The table read.
    columns, units : mapping, optional
        ``dataset.columns`` / ``dataset.units``.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
    """
    found = {r: find_column(table, r, columns) for r in ("storage", "loss", "complex", "tan_delta")}

    def get(role):
        return numeric(table, found[role], role, units)

    if found["storage"] and found["loss"]:
        storage, loss = get("storage"), get("loss")
    elif found["complex"] and found["tan_delta"]:
        delta = np.arctan(get("tan_delta"))
        storage, loss = get("complex") * np.cos(delta), get("complex") * np.sin(delta)
    elif found["storage"] and found["tan_delta"]:
        storage = get("storage")
        loss = storage * get("tan_delta")
    elif found["storage"]:  # E' alone: shifted on it, the card fitted to it, E'' implied
        storage = get("storage")
        loss = np.full(storage.shape, np.nan)
    else:
        raise InputError(
            table.source,
            "need a storage modulus (alone, or with the loss modulus or tan delta), or "
            f"complex modulus and tan delta (columns: {sorted(table.columns)}; map them in "
            "dataset.columns)",
        )
    for values, role in ((storage, "storage"), (loss, "loss")):
        bad = np.flatnonzero(values <= 0)  # NaN (not measured) compares False
        if bad.size:
            name = found[role] or found["tan_delta"]
            raise InputError(
                table.source,
                f"{role} modulus must be positive",
                where=f"row {table.rows[bad[0]]}, column {name!r}",
            )
    return storage, loss


def _temperatures(table, columns, units) -> np.ndarray:
    name = find_column(table, "temperature", columns)
    if name is not None:
        return numeric(table, name, "temperature", units)
    meta = table.metadata.get("temperature") or table.metadata.get("temperature_setpoint")
    if meta is None:
        raise InputError(
            table.source,
            "no temperature column and no '# temperature [degC]: ...' line",
        )
    value, unit = meta
    unit = unit or (units or {}).get("temperature")
    one = Table(table.source, {"t": pd.Series([value])}, {"t": unit}, np.array([1]))
    return np.full(len(table.rows), numeric(one, "t", "temperature")[0])


def _group(table, T, columns, tolerance) -> np.ndarray:
    segment = find_column(table, "segment", columns)
    if segment is not None:
        return table.columns[segment].astype(str).str.strip().to_numpy()
    order = np.argsort(T, kind="stable")
    labels = np.empty(T.size, dtype=object)
    start, k = 0, 0
    for n in range(1, T.size + 1):
        if n == T.size or T[order[n]] - T[order[start]] > tolerance:
            labels[order[start:n]] = f"{Path(table.source).stem}_{k + 1}"
            start, k = n, k + 1
    return labels


def read_frequency_sweeps(files, options: Mapping | None = None) -> pd.DataFrame:
    """Read isothermal frequency sweeps from CSV / spreadsheet files.

    Parameters
    ----------
    files : iterable of str or Path
        One sweep per file, or long tables of several.
    options : mapping, optional
        ``dataset`` + ``ingest`` config keys: ``columns``, ``units``, ``sheet``,
        ``temperature_tolerance_C``.

    Returns
    -------
    pandas.DataFrame
        ``segment, temperature_C, omega_rad_s, storage_MPa, loss_MPa`` (the sweep's mean
        temperature; sorted by temperature and frequency).
    """
    options = dict(options or {})
    columns, units = options.get("columns"), options.get("units")
    tolerance = float(options.get("temperature_tolerance_C", 1.0))
    parts, errors = [], []
    for path in files:
        try:
            table = read_table(path, sheet=options.get("sheet"))
            if find_column(table, "time", columns) and not find_column(table, "frequency", columns):
                raise InputError(
                    path,
                    "a time column but no frequency column: this is "
                    "relaxation data (dataset.format: segments or long)",
                )
            fname = find_column(table, "frequency", columns)
            if fname is None:
                raise InputError(path, f"no frequency column (columns: {sorted(table.columns)})")
            omega = numeric(table, fname, "frequency", units)
            storage, loss = storage_and_loss(table, columns, units)
            T = _temperatures(table, columns, units)
            labels = _group(table, T, columns, tolerance)
            columns_read = {"T": T, "omega": omega, "storage": storage, "loss": loss}
            parts.append(_sweeps_of_file(path, labels, columns_read, tolerance))
        except InputError as exc:
            errors.append(exc)
    if errors:
        raise InputError("frequency sweeps", "; ".join(str(e) for e in errors[:5]))
    if not parts:
        raise InputError("frequency sweeps", "no files")
    frame = pd.concat(parts, ignore_index=True)
    if frame["segment"].duplicated().any() and len(parts) > 1:
        frame["segment"] = frame["segment"]  # labels are per file already
    return frame.sort_values(["temperature_C", "omega_rad_s"], ignore_index=True)


def _sweeps_of_file(path, labels, values: dict, tolerance) -> pd.DataFrame:
    T, omega, storage, loss = (values[k] for k in ("T", "omega", "storage", "loss"))
    out = []
    for label in pd.unique(labels):
        take = np.flatnonzero(labels == label)
        if np.ptp(T[take]) > 2.0 * tolerance:
            raise InputError(
                path,
                f"sweep {label!r} spans {np.ptp(T[take]):.3g} degC: not isothermal",
                where="column 'temperature'",
            )
        order = take[np.argsort(omega[take], kind="stable")]
        if np.any(np.diff(omega[order]) <= 0) or order.size < 4:
            raise InputError(path, f"sweep {label!r}: needs >= 4 distinct frequencies")
        check_frequency(path, omega[order], storage[order], label)
        out.append(
            pd.DataFrame(
                {
                    "segment": str(label),
                    "temperature_C": float(np.mean(T[take])),
                    "omega_rad_s": omega[order],
                    "storage_MPa": storage[order],
                    "loss_MPa": loss[order],
                }
            )
        )
    return pd.concat(out, ignore_index=True)
