"""Parameter sweeps over configuration fields, serial, on a process pool or on Dask.

``sweep(base, {"lift_angle_deg": [...], "pressure_MPa": [...]}, outputs=[...])``
evaluates :func:`roadform.study.evaluate` on the Cartesian grid of the given
values and returns an ``xarray.Dataset`` with one dimension per swept field.
Points are grouped into chunks (one task each, so task overhead stays small);
with a ``store`` folder every finished chunk is written there as a netCDF
file and a rerun resumes from them.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from typing import Any, Iterable, Sequence

import numpy as np

from .config import RoadheaderConfig
from .errors import ParameterError, ParameterTypeError
from .study import DEFAULT_OUTPUTS, OUTPUTS, StudySettings, _resolve, evaluate, set_fields

__all__ = ["sweep", "sweep_points"]


def _xarray():
    try:
        import xarray
    except ImportError:
        raise ImportError("sweeps need xarray: pip install 'roadform[sweep]'") from None
    return xarray


def _axes(axes: dict[str, Sequence[Any]]) -> dict[str, list]:
    if not isinstance(axes, dict) or not axes:
        raise ParameterError("axes", axes, "a non-empty dict {field name: list of values}")
    out = {}
    for name, values in axes.items():
        _resolve(name)  # raises for an unknown field
        vals = list(np.atleast_1d(np.asarray(values)).tolist())
        if not vals:
            raise ParameterError(f"axes[{name!r}]", values, "at least one value")
        out[name] = vals
    return out


def sweep_points(axes: dict[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """The grid's points in C order (last field fastest), each a {field: value} dict."""
    axes = _axes(axes)
    names = list(axes)
    shape = [len(axes[n]) for n in names]
    return [{n: axes[n][i] for n, i in zip(names, idx)} for idx in np.ndindex(*shape)]


def _evaluate_chunk(base: dict, points: list[dict[str, Any]], outputs: tuple[str, ...],
                    settings: dict) -> np.ndarray:
    """Worker: the outputs of a list of points, shape (len(points), len(outputs))."""
    config = RoadheaderConfig.from_dict(base)
    st = StudySettings(**settings)
    rows = []
    for point in points:
        values = evaluate(set_fields(config, point), outputs, st)
        rows.append([values[o] for o in outputs])
    return np.array(rows, dtype=float).reshape(len(points), len(outputs))


def _progress(total: int, enabled: bool, desc: str):
    if not enabled:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc=desc, unit="pt")


class _Store:
    """A folder of finished chunks (netCDF) and the manifest that says what they belong to."""

    def __init__(self, path: str, manifest: dict):
        self.path = os.fspath(path)
        os.makedirs(self.path, exist_ok=True)
        man = os.path.join(self.path, "manifest.json")
        if os.path.exists(man):
            with open(man, encoding="utf-8") as fh:
                old = json.load(fh)
            if old != manifest:
                raise ParameterError("store", self.path, "a folder of the same sweep (its manifest.json "
                                     "describes a different sweep; use a new folder)")
        else:
            _atomic_write(man, json.dumps(manifest, indent=1, sort_keys=True).encode())

    def chunk_path(self, i: int) -> str:
        return os.path.join(self.path, f"chunk_{i:06d}.nc")

    def done(self, i: int) -> bool:
        return os.path.exists(self.chunk_path(i))

    def write(self, i: int, indices: np.ndarray, values: np.ndarray, outputs: Sequence[str]) -> None:
        xr = _xarray()
        ds = xr.Dataset({o: ("point", values[:, k]) for k, o in enumerate(outputs)},
                        coords={"point": indices})
        fd, tmp = tempfile.mkstemp(dir=self.path, suffix=".tmp")
        os.close(fd)
        ds.to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, self.chunk_path(i))  # a chunk appears whole or not at all

    def read(self, i: int, outputs: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        xr = _xarray()
        with xr.open_dataset(self.chunk_path(i), engine="h5netcdf") as ds:
            return ds["point"].values, np.column_stack([ds[o].values for o in outputs])


def _atomic_write(path: str, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", suffix=".tmp")
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
    os.replace(tmp, path)


def sweep(base: RoadheaderConfig, axes: dict[str, Sequence[Any]], outputs: Iterable[str] = DEFAULT_OUTPUTS,
          *, settings: StudySettings = StudySettings(), executor: Any = "process",
          max_workers: int | None = None, chunk_size: int | None = None, store: str | None = None,
          progress: bool = True):
    """Evaluate a grid of configurations and return an ``xarray.Dataset``.

    Parameters
    ----------
    base : RoadheaderConfig
        Every point starts from it.
    axes : dict
        Field name (external, unit-suffixed: ``"lift_angle_deg"``,
        ``"pressure_MPa"``, ``"operation.slew_angle_deg"`` ...) -> values in
        that unit.  One dimension per field, in this order.
    outputs : iterable of str
        Names from :data:`roadform.study.OUTPUTS`.
    settings : StudySettings
        Swing duration, number of cuts, load, tolerance.
    executor : "serial", "process" or dask.distributed.Client
        Where chunks run: in this process, on a local process pool (default,
        all cores) or on a Dask cluster.
    max_workers : int, optional
        Size of the process pool (default: the number of cores).
    chunk_size : int, optional
        Points per task; default about four tasks per worker, at most 256 points.
    store : path, optional
        Folder for checkpoints: each finished chunk is written as a netCDF file;
        rerunning the same sweep with the same folder computes only the missing
        chunks.
    progress : bool
        Show a tqdm progress bar (if tqdm is installed).

    Returns
    -------
    xarray.Dataset
        One variable per output (units in ``attrs``), coordinates the swept
        values; ``attrs`` hold the base configuration (TOML), the settings and
        the roadform version.
    """
    from . import __version__

    xr = _xarray()
    if not isinstance(base, RoadheaderConfig):
        raise ParameterTypeError(f"base must be a RoadheaderConfig, got {type(base).__name__}")
    axes = _axes(axes)
    outputs = tuple(outputs)
    bad = [o for o in outputs if o not in OUTPUTS]
    if bad or not outputs:
        raise ParameterError("outputs", bad[0] if bad else outputs, "one or more of " + ", ".join(OUTPUTS))
    if not isinstance(settings, StudySettings):
        raise ParameterTypeError(f"settings must be a StudySettings, got {type(settings).__name__}")
    points = sweep_points(axes)
    n = len(points)

    kind = executor if isinstance(executor, str) else "dask"
    if kind not in ("serial", "process", "dask"):
        raise ParameterError("executor", executor, "'serial', 'process' or a dask.distributed.Client")
    if kind == "dask" and not hasattr(executor, "submit"):
        raise ParameterTypeError(f"executor must be 'serial', 'process' or a dask Client, got {executor!r}")
    workers = max_workers or os.cpu_count() or 1
    if kind == "dask":
        workers = max(1, len(executor.scheduler_info().get("workers", {})))
    if chunk_size is None:
        chunk_size = max(1, min(256, math.ceil(n / (4 * workers))))
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ParameterError("chunk_size", chunk_size, "an integer >= 1")
    chunks = [np.arange(i, min(i + chunk_size, n)) for i in range(0, n, chunk_size)]

    base_dict = base.to_dict()
    settings_dict = asdict(settings)
    manifest = {"axes": axes, "outputs": list(outputs), "settings": settings_dict, "base": base_dict,
                "chunk_size": chunk_size}
    keeper = _Store(store, manifest) if store is not None else None

    values = np.full((n, len(outputs)), np.nan)
    todo = []
    for i, idx in enumerate(chunks):
        if keeper is not None and keeper.done(i):
            got_idx, got = keeper.read(i, outputs)
            values[got_idx] = got
        else:
            todo.append(i)
    bar = _progress(n, progress, "roadform sweep")
    if bar is not None:
        bar.update(n - sum(len(chunks[i]) for i in todo))

    def finish(i: int, result: np.ndarray) -> None:
        values[chunks[i]] = result
        if keeper is not None:
            keeper.write(i, chunks[i], result, outputs)
        if bar is not None:
            bar.update(len(chunks[i]))

    def args(i: int):
        return (base_dict, [points[j] for j in chunks[i]], outputs, settings_dict)

    try:
        if kind == "serial" or not todo:
            for i in todo:
                finish(i, _evaluate_chunk(*args(i)))
        elif kind == "process":
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(_evaluate_chunk, *args(i)): i for i in todo}
                for fut in as_completed(futures):
                    finish(futures[fut], fut.result())
        else:
            from distributed import as_completed as dask_completed

            futures = {executor.submit(_evaluate_chunk, *args(i), pure=False): i for i in todo}
            for fut in dask_completed(list(futures)):
                finish(futures[fut], fut.result())
    finally:
        if bar is not None:
            bar.close()

    names = list(axes)
    shape = tuple(len(axes[k]) for k in names)
    dims = [k.replace(".", "__") for k in names]
    data = {o: (dims, values[:, k].reshape(shape), {"units": OUTPUTS[o]}) for k, o in enumerate(outputs)}
    coords = {d: np.asarray(axes[k]) for d, k in zip(dims, names)}
    return xr.Dataset(data, coords=coords, attrs={
        "roadform_version": __version__, "base_config_toml": base.to_toml(),
        "settings": json.dumps(settings_dict), "swept_fields": json.dumps(names)})
