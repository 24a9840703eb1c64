"""Isothermal frequency sweeps as input (``dataset.format: frequency``).

Each file (CSV, ``.xlsx``, ``.xls``; see :mod:`smpvisco.identification.formats.role_table`)
holds one isothermal sweep or many (a long table with a ``segment`` or ``temperature``
column). Columns by role: ``frequency`` (Hz or rad/s), ``storage`` and ``loss``, or
``complex`` (|E*|) and ``tan_delta``, or ``storage`` and ``tan_delta``; ``temperature`` as
a column or as ``# temperature [degC]: ...`` metadata, and a set point (``Tr``, ``t_set`` or
``# temperature_setpoint`` metadata) beside a measured column (``Ts``, ``T``): the one used
is ``dataset.temperature_column`` (default measured), both are recorded and checked against
each other. A file with one modulus (E' alone, E'' alone, |E*| alone) is read with the
others NaN and the channels measured recorded. Rows are grouped into sweeps by ``segment``
if present, else by the set-point column, else a file with a set point in its metadata is
one sweep, else by temperature (readings within ``temperature_tolerance_C`` of each other).

Before any file is written, every sweep and the dataset are checked by the shared checks
(:mod:`smpvisco.identification.formats.checks`): repeated frequencies, moduli out of range
or jumping, sweeps not isothermal, the set point far from the measured temperature, two
sweeps at one temperature, a sweep whose moduli overlap neither neighbour. Problems are
collected: one line per file.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats import checks
from smpvisco.identification.formats.domain import check_frequency
from smpvisco.identification.formats.role_table import Table, find_column, numeric, read_table

SWEEP_COLUMNS = ("segment", "temperature_C", "omega_rad_s", "storage_MPa", "loss_MPa")


# the channels a file may give, each by itself or as a pair that gives E' and E''
CHANNELS = ("storage", "loss", "complex")
# A furnace set point and the specimen thermocouple differ by a degree or two in a normal
# test; 5 degC apart means a mislabelled set point or the wrong file (as for segments).
SETPOINT_TOLERANCE_C = 5.0


def moduli(table, columns=None, units=None) -> dict:
    """E' and E'' (MPa) of a table, with the channels measured.

    Storage + loss; complex + tan d, storage + tan d or loss + tan d (both derived); else
    one channel alone (E', E'' or |E*|), the others NaN.

    Returns
    -------
    dict
        ``storage``, ``loss`` (arrays, NaN where not measured), ``complex`` (array or None:
        only when |E*| is all there is), ``channels`` (names measured, as written),
        ``columns`` (role -> column).
    """
    found = {r: find_column(table, r, columns) for r in (*CHANNELS, "tan_delta")}
    get = {r: (lambda r=r: numeric(table, found[r], r, units)) for r in found}
    n = len(table.rows)
    nan = np.full(n, np.nan)
    storage = loss = complex_ = None
    if found["storage"] and found["loss"]:
        storage, loss = get["storage"](), get["loss"]()
    elif found["tan_delta"] and (found["complex"] or found["storage"] or found["loss"]):
        tan = get["tan_delta"]()
        if found["complex"]:
            delta = np.arctan(tan)
            E = get["complex"]()
            storage, loss = E * np.cos(delta), E * np.sin(delta)
        elif found["storage"]:
            storage = get["storage"]()
            loss = storage * tan
        else:
            loss = get["loss"]()
            storage = loss / tan
    elif found["storage"] or found["loss"] or found["complex"]:
        storage = get["storage"]() if found["storage"] else nan
        loss = get["loss"]() if found["loss"] else nan
        if not (found["storage"] or found["loss"]):
            complex_ = get["complex"]()
    else:
        raise InputError(
            table.source,
            "no modulus column: need storage (E'), loss (E''), complex (|E*|) moduli, or "
            f"one of them with tan delta (columns: {sorted(table.columns)}; map them in "
            "dataset.columns)",
        )
    channels = [r for r in (*CHANNELS, "tan_delta") if found[r]]
    return {
        "storage": storage,
        "loss": loss,
        "complex": complex_,
        "channels": channels,
        "columns": {r: found[r] for r in channels},
    }


def storage_and_loss(table, columns=None, units=None) -> tuple[np.ndarray, np.ndarray]:
    """E' and E'' (MPa), NaN where the table does not give them (see :func:`moduli`)."""
    m = moduli(table, columns, units)
    return m["storage"], m["loss"]


def _temperatures(table, columns, units, choice: str) -> dict:
    """The temperature used (``measured`` or ``setpoint``), the measured column and the set
    point (column or metadata) where given, and where each was found."""
    measured_name = find_column(table, "temperature", columns)
    setpoint_name = find_column(table, "setpoint", columns)
    n = len(table.rows)
    out = {"measured": None, "setpoint": None, "setpoint_where": None, "setpoint_column": False}
    if measured_name is not None:
        out["measured"] = numeric(table, measured_name, "temperature", units)
        out["measured_where"] = f"column {measured_name!r}"
    if setpoint_name is not None:
        out["setpoint"] = numeric(table, setpoint_name, "setpoint", units)
        out["setpoint_where"] = f"column {setpoint_name!r}"
        out["setpoint_column"] = True
    else:
        key = next(
            (k for k in ("temperature_setpoint", "temperature") if k in table.metadata), None
        )
        if key is not None:
            value, unit = table.metadata[key]
            unit = unit or (units or {}).get("temperature")
            one = Table(table.source, {"t": pd.Series([value])}, {"t": unit}, np.array([1]))
            out["setpoint"] = np.full(n, numeric(one, "t", "temperature")[0])
            out["setpoint_where"] = f"metadata {key!r}"
    if out["measured"] is None and out["setpoint"] is None:
        raise InputError(
            table.source,
            "no temperature column and no '# temperature [degC]: ...' line",
        )
    use_setpoint = out["measured"] is None or choice == "setpoint" and out["setpoint"] is not None
    out["used"] = out["setpoint"] if use_setpoint else out["measured"]
    out["used_name"] = "setpoint" if use_setpoint else "measured"
    out["where"] = out["setpoint_where"] if use_setpoint else out["measured_where"]
    return out


def _group(table, temps: dict, columns, tolerance) -> np.ndarray:
    segment = find_column(table, "segment", columns)
    if segment is not None:
        return table.columns[segment].astype(str).str.strip().to_numpy()
    stem = Path(table.source).stem
    if temps["setpoint_column"]:
        keys = np.round(temps["setpoint"], 6)
        first = {k: i for i, k in reversed(list(enumerate(keys)))}
        order = {k: j for j, k in enumerate(sorted(first, key=first.get))}
        return np.array([f"{stem}_{order[k] + 1}" for k in keys], dtype=object)
    if temps["setpoint"] is not None:
        return np.full(len(table.rows), f"{stem}_1", dtype=object)  # one sweep per file
    T = temps["used"]
    order = np.argsort(T, kind="stable")
    labels = np.empty(T.size, dtype=object)
    start, k = 0, 0
    for n in range(1, T.size + 1):
        if n == T.size or T[order[n]] - T[order[start]] > tolerance:
            labels[order[start:n]] = f"{stem}_{k + 1}"
            start, k = n, k + 1
    return labels


def _file_sweeps(path, options: Mapping, tolerance: float):
    """The sweeps of one file (a frame) and their isotherms and report entries."""
    columns, units = options.get("columns"), options.get("units")
    table = read_table(path, sheet=options.get("sheet"), header_rows=options.get("header_rows"))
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
    bad = np.flatnonzero(omega <= 0)
    if bad.size:
        raise InputError(
            path,
            f"frequency {omega[bad[0]]:.6g} rad/s must be positive",
            f"row {table.rows[bad[0]]}",
        )
    mod = moduli(table, columns, units)
    temps = _temperatures(table, columns, units, options.get("temperature_column") or "measured")
    labels = _group(table, temps, columns, tolerance)
    setpoint_tolerance = float(options.get("setpoint_tolerance_C", SETPOINT_TOLERANCE_C))
    parts, isotherms, entries = [], [], []
    for label in pd.unique(labels):
        take = np.flatnonzero(labels == label)
        frame, isotherm, entry = _one_sweep(
            table,
            str(label),
            take,
            omega,
            mod=mod,
            temps=temps,
            tolerances=(tolerance, setpoint_tolerance),
        )
        parts.append(frame)
        isotherms.append(isotherm)
        entries.append(entry)
    layout = {**table.layout, "channels": mod["channels"], "temperature_used": temps["used_name"]}
    frame = pd.DataFrame({name: np.concatenate([p[name] for p in parts]) for name in parts[0]})
    return frame, isotherms, entries, layout


def _one_sweep(table, label, take, omega, *, mod, temps, tolerances):
    path, rows = table.source, table.rows
    tolerance, setpoint_tolerance = tolerances
    T = temps["used"][take]
    if np.ptp(T) > 2.0 * tolerance:
        raise InputError(
            path,
            f"sweep {label!r} spans {np.ptp(T):.3g} degC: not isothermal (tolerance "
            f"{tolerance} degC)",
            where=temps["where"],
        )
    order = take[np.argsort(omega[take], kind="stable")]
    checks.check_axis(path, omega[order], rows[order], "frequency", "rad/s")
    if order.size < 4:
        raise InputError(path, f"sweep {label!r}: {order.size} frequencies, at least 4 needed")
    measured = {r: mod[r] for r in CHANNELS if mod[r] is not None and np.isfinite(mod[r]).any()}
    for role, values in measured.items():
        checks.check_modulus(path, values[order], rows[order], mod["columns"].get(role, role))
    if temps["measured"] is not None and temps["setpoint"] is not None:
        checks.check_setpoint(
            path,
            float(np.mean(temps["setpoint"][take])),
            float(np.mean(temps["measured"][take])),
            setpoint_tolerance,
            temps["setpoint_where"],
        )
    first = next(iter(measured.values()))
    if "storage" in measured:
        check_frequency(path, omega[order], mod["storage"][order], label)
    # the sweep's columns as arrays: one frame per file is built from them (a frame per
    # sweep cost more than the sweep's checks)
    frame = {
        "segment": np.full(order.size, label, dtype=object),
        "temperature_C": np.full(order.size, float(np.mean(T))),
        "omega_rad_s": omega[order],
        "storage_MPa": mod["storage"][order],
        "loss_MPa": mod["loss"][order],
    }
    if mod["complex"] is not None:
        frame["complex_MPa"] = mod["complex"][order]
    isotherm = checks.Isotherm(
        path, label, float(np.mean(T)), float(np.min(first[order])), float(np.max(first[order]))
    )
    entry = {
        "file": path,
        "segment": label,
        "temperature_C": float(np.mean(T)),
        "temperature_measured_C": None
        if temps["measured"] is None
        else float(np.mean(temps["measured"][take])),
        "temperature_setpoint_C": None
        if temps["setpoint"] is None
        else float(np.mean(temps["setpoint"][take])),
        "n_points": int(order.size),
    }
    return frame, isotherm, entry


def read_frequency_sweeps(files, options: Mapping | None = None) -> pd.DataFrame:
    """Read isothermal frequency sweeps from text or spreadsheet files.

    Parameters
    ----------
    files : iterable of str or Path
        One sweep per file, or tables of several.
    options : mapping, optional
        ``dataset`` + ``ingest`` config keys: ``columns``, ``units``, ``sheet``,
        ``header_rows``, ``temperature_column``, ``temperature_tolerance_C``.

    Returns
    -------
    pandas.DataFrame
        ``segment, temperature_C, omega_rad_s, storage_MPa, loss_MPa`` (the sweep's mean
        temperature; sorted by temperature and frequency; ``complex_MPa`` too when |E*| is
        the only modulus); ``frame.attrs["ingest"]``: per file its layout (encoding,
        delimiter, header rows, channels, temperature used) and per sweep its measured and
        set-point temperatures.
    """
    options = dict(options or {})
    tolerance = float(options.get("temperature_tolerance_C", 1.0))
    parts, isotherms, entries, layouts, errors = [], [], [], {}, []
    for path in files:
        try:
            frame, iso, entry, layout = _file_sweeps(str(path), options, tolerance)
        except InputError as exc:
            errors.append(exc)
            continue
        parts.append(frame)
        isotherms += iso
        entries += entry
        layouts[str(path)] = layout
    if not errors:
        errors = checks.check_isotherms(isotherms, tolerance, "sweep")
    checks.raise_collected(errors)
    if not parts:
        raise InputError("dataset", "no files", where="dataset.path")
    frame = pd.concat(parts, ignore_index=True)
    frame = frame.sort_values(["temperature_C", "omega_rad_s"], ignore_index=True)
    frame.attrs["ingest"] = {"files": layouts, "sweeps": entries}
    return frame
