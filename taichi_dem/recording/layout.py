"""The layout of a run's checkpoint: what its arrays and the run's output files hold, as a
plain description, its fingerprint, and the rule by which a continuation accepts or refuses
a changed one (no Taichi).

A checkpoint (rundir.save_checkpoint) stores its layout as indented JSON (``layout``, the
readable description) and its fingerprint (``layout_fingerprint``: the first 16 hex digits
of the SHA-256 of the layout's canonical JSON). The layout has three parts:

``particles``
    The per-particle record (engine/state.py ``record_layout``): name -> [width, dtype].
``contacts``
    The contact history (engine/contact_law.py ``history_layout``): ``parts`` (sub-model
    kind -> [model, width]), ``width`` (a contact slot's history components), ``walls`` (the
    system's walls, by class, in their order) and ``wall_slots`` (max(1, walls): the second
    axis of the wall history, shaped (particles, wall_slots, width)).
``outputs``
    The variable table (variables.py) of the files the run writes: ``files`` (file ->
    [record dimension, [fixed dimensions]]) and ``variables`` ("file/name" -> [[dims],
    dtype, packed], packed: CF-packed, variables.PACKED).

On --resume and --extend (``changes``) the checkpoint's layout is compared with this code's
for the run's spec, part by part:

* particles, contacts: any difference is refused (a quantity added, removed, or of another
  width or type; a history of another width or order; other walls). The engine restores
  every array of the record and of the history from the checkpoint: a checkpoint without one,
  or with one of another shape, cannot be continued bit for bit.
* outputs: the run's files were made by the table the checkpoint records, and an existing
  file keeps its variables as they are (writers.RecordFile): what a continuation does with
  them decides. Refused: a file the run writes now but did not (it has no records to
  continue), a file whose record dimension or fixed dimensions changed, a variable whose
  dims changed (records would not line up), and a variable's dtype change that the file's
  variable cannot hold: new values written into the old type would lose meaning. Accepted
  (and listed in the continuation's history.jsonl entry): a variable added (the file gains
  it, its earlier records hold the fill value), a variable or a file no longer written
  (kept as it is; a dropped variable's later records hold the fill value), and a dtype
  change where the file's old type holds the new values: the old one is a float (values are
  stored at the file's precision, as they were before: frames' slab_x, slab_z, slab_vz,
  float32 before they were CF-packed int16, stay float32 in a run that began as float32),
  or CF-packed (its scale_factor converts, clipping counted), or an integer at least as
  wide as the new integer type. The comparison is of the recorded table, not of the file:
  a file made under an older table than the checkpoint's may hold a type the checkpoint
  does not name, which can only make a refusal stricter than needed.

A checkpoint of format 3 (before layouts were recorded) has its layout reconstructed
(``reconstructed``): particles and contact history from the shapes of its arrays (the
quantities of this code's record it holds), outputs from the run's files themselves.
"""

import hashlib
import json
from pathlib import Path

from .variables import FILES, PACKED, of_file, written


def current(spec, wall_kinds: list[str]) -> dict:
    """This code's layout for ``spec`` (its contact law and output section), the system's
    walls named by ``wall_kinds`` (their classes, in the engine's order)."""
    from ..engine.contact_law import history_layout  # Taichi: imported on use, not by the readers of a run
    from ..engine.state import record_layout

    c = spec.contact
    contacts = {**history_layout(c.normal, c.damping, c.tangential, c.rolling), "walls": list(wall_kinds),
                "wall_slots": max(1, len(wall_kinds))}
    files = written(spec.output)
    return {"particles": record_layout(), "contacts": contacts,
            "outputs": {"files": {f: [FILES[f][0], list(FILES[f][1])] for f in files},
                        "variables": {f"{v.file}/{v.name}": [list(v.dims), v.dtype, (v.file, v.name) in PACKED]
                                      for f in files for v in of_file(f)}}}


def fingerprint(layout: dict) -> str:
    """16 hex digits of the SHA-256 of the layout's canonical JSON."""
    return hashlib.sha256(json.dumps(layout, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]


def to_text(layout: dict) -> str:
    """The layout as stored in a checkpoint: indented JSON, one a reader can read."""
    return json.dumps(layout, indent=1)


def reconstructed(state: dict, run_dir: Path) -> dict:
    """The layout of a format-3 checkpoint (``state``, its arrays) of the run in ``run_dir``:
    of this code's per-particle quantities the ones it holds, with their widths; its contact
    history's width and wall slots; the run's output files as they are (a file missing or
    unreadable: None, which the comparison leaves to the outputs' own check)."""
    from ..engine.state import record_layout
    from .writers import netCDF4  # the writers' import sets HDF5's file locking off first

    def width(a):
        return 1 if a.ndim == 1 else int(a.shape[1])

    particles = {name: [width(state[name]), state[name].dtype.str[1:]] for name in record_layout() if name in state}
    contacts = {}
    if "contact_history" in state:
        contacts["width"] = int(state["contact_history"].shape[-1])
    if "wall_history" in state:
        contacts["wall_slots"] = int(state["wall_history"].shape[1])
    files, variables = {}, {}
    for f in FILES:
        path = run_dir / f"{f}.nc"
        if not path.exists():
            files[f] = None
            continue
        try:
            with netCDF4.Dataset(path) as ds:
                dims = list(ds.dimensions)
                files[f] = [dims[0], dims[1:]]
                for name, var in ds.variables.items():
                    variables[f"{f}/{name}"] = [list(var.dimensions), var.dtype.str[1:],
                                                "scale_factor" in var.ncattrs()]
        except (OSError, RuntimeError, IndexError):
            files[f] = None
    return {"particles": particles, "contacts": contacts, "outputs": {"files": files, "variables": variables}}


def _dims(dims) -> str:
    return f"({', '.join(dims)}{',' if len(dims) == 1 else ''})"


def _dtype(dtype: str, packed: bool) -> str:
    return f"{dtype} (CF-packed)" if packed else dtype


def _holds(old: str, old_packed: bool, new: str) -> bool:
    """Whether a file's variable of type ``old`` holds the values of type ``new``."""
    return old[0] == "f" or old_packed or (old[0] == new[0] == "i" and int(new[1:]) <= int(old[1:]))


def changes(stored: dict, now: dict) -> tuple[list[str], list[str]]:
    """The differences of a checkpoint's layout ``stored`` from this code's ``now``, by the
    rule of the module's docstring: (refused, accepted), each a list of phrases naming a
    change ("per-particle record: 'spin' added", "variable frames/slab_x: dtype f4 -> i2
    (CF-packed), ...")."""
    refused, accepted = [], []
    old, new = stored["particles"], now["particles"]
    for name in new:
        if name not in old:
            refused.append(f"per-particle record: {name!r} added")
        elif old[name] != new[name]:
            refused.append(f"per-particle record: {name!r} width, dtype {old[name][0]}, {old[name][1]} -> "
                           f"{new[name][0]}, {new[name][1]}")
    refused += [f"per-particle record: {name!r} removed" for name in old if name not in new]
    old, new = stored["contacts"], now["contacts"]
    words = {"parts": "sub-models' histories", "width": "history components per contact",
             "walls": "walls", "wall_slots": "wall history slots per particle"}
    for key in new:
        if key in old and old[key] != new[key]:
            refused.append(f"contact history: {words.get(key, key)} {old[key]} -> {new[key]}")
    old, new = stored["outputs"], now["outputs"]
    ofiles, nfiles = old["files"], new["files"]
    common = set()
    for f in nfiles:
        if f not in ofiles:
            refused.append(f"output {f}.nc: added (the run has no records of it to continue)")
        elif ofiles[f] is None:
            continue  # missing or unreadable: the outputs' own check names it
        elif ofiles[f] != nfiles[f]:
            refused.append(f"output {f}.nc: dimensions {ofiles[f][0]} + {_dims(ofiles[f][1])} -> "
                           f"{nfiles[f][0]} + {_dims(nfiles[f][1])}")
        else:
            common.add(f)
    accepted += [f"output {f}.nc: no longer written (kept as it is)" for f in ofiles
                 if f not in nfiles and ofiles[f] is not None]
    ovars, nvars = old["variables"], new["variables"]
    for key in sorted(set(ovars) | set(nvars), key=lambda k: (list(FILES).index(k.split("/")[0])
                                                               if k.split("/")[0] in FILES else len(FILES), k)):
        if key.split("/")[0] not in common:
            continue
        if key not in ovars:
            accepted.append(f"variable {key}: added (its earlier records hold the fill value)")
        elif key not in nvars:
            accepted.append(f"variable {key}: no longer written (its later records hold the fill value)")
        else:
            (odims, otype, opacked), (ndims, ntype, npacked) = ovars[key], nvars[key]
            if odims != ndims:
                refused.append(f"variable {key}: dims {_dims(odims)} -> {_dims(ndims)}")
            elif (otype, opacked) != (ntype, npacked):
                change = f"variable {key}: dtype {_dtype(otype, opacked)} -> {_dtype(ntype, npacked)}"
                if _holds(otype, opacked, ntype):
                    accepted.append(f"{change} (the file keeps {otype})")
                else:
                    refused.append(f"{change} (the file's {otype} cannot hold the new values)")
    return refused, accepted
