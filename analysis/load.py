"""Open run directories as xarray datasets."""

import json
from dataclasses import dataclass
from pathlib import Path

import xarray as xr

from taichi_dem.recording.rundir import run_state  # no Taichi: status and lock files only


@dataclass
class Run:
    """One run directory: its four datasets, resolved spec and status. A digest
    (analysis.digest) has no tracers or snapshots: those are None."""

    path: Path
    spec: dict
    status: dict
    series: xr.Dataset
    tracers: xr.Dataset | None
    profiles: xr.Dataset
    snapshots: xr.Dataset | None

    @property
    def name(self) -> str:
        return self.spec.get("name", self.path.name)

    @property
    def period(self) -> float:
        """T = 1/f [s]."""
        return 1.0 / self.spec["vibration"]["frequency"]

    @property
    def diameter(self) -> float:
        return self.spec["particles"]["diameter"]

    @property
    def walls(self) -> list[dict]:
        """The walls as drawn in the plane y = 0 (walls.json; for a run written before that
        file existed, derived from its spec by the same wall classes)."""
        path = self.path / "walls.json"
        if path.exists():
            return json.loads(path.read_text())["walls"]
        from taichi_dem.experiment.silo import wall_outlines  # no Taichi
        from taichi_dem.model.spec import RunSpec

        return wall_outlines(RunSpec.model_validate(self.spec))


def load_run(path) -> Run:
    """Load a run directory or its digest; small files are read into memory, snapshots
    lazily; tracers and snapshots are None where their files are absent (a digest)."""
    path = Path(path)
    if not (path / "timeseries.nc").exists():
        raise FileNotFoundError(f"{path}: not a run directory (no timeseries.nc)")
    status_file = path / "status.json"
    spec = json.loads((path / "spec.json").read_text())
    data = dict(series=xr.load_dataset(path / "timeseries.nc"), profiles=xr.load_dataset(path / "profiles.nc"),
                tracers=xr.load_dataset(path / "tracers.nc") if (path / "tracers.nc").exists() else None,
                snapshots=xr.open_dataset(path / "snapshots.nc") if (path / "snapshots.nc").exists() else None)
    for ds in data.values():  # runs written before the files carried g
        if ds is not None:
            ds.attrs.setdefault("gravity_m_s2", spec["gravity"])
    status = json.loads(status_file.read_text()) if status_file.exists() else {}
    if status.get("state") == "running":  # its process may be gone (killed, crashed): say so
        status["state"] = run_state(path)
    return Run(path=path, spec=spec, status=status, **data)


def run_labels(runs) -> list[str]:
    """The runs' spec names, or their directory names where spec names repeat."""
    names = [r.name for r in runs]
    return names if len(set(names)) == len(names) else [r.path.name for r in runs]


def load_runs(paths, labels=None) -> xr.Dataset:
    """Time series of several runs in one dataset along a ``run`` dimension (labelled by
    the runs' names unless ``labels`` is given); times are aligned by an outer join."""
    runs = [load_run(p) for p in paths]
    labels = list(labels) if labels is not None else run_labels(runs)
    if len(set(labels)) != len(labels):
        raise ValueError(f"run labels must be unique, got {labels}")
    ds = xr.concat([r.series for r in runs], dim="run", join="outer")
    ds = ds.assign_coords(run=("run", labels))
    ds["run"].attrs.update(long_name="run", units="1")
    return ds
