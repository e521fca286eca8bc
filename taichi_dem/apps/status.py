"""``taichi-dem status DIR [--json]`` — where a run stands and how it is doing, from its
directory alone (no lock taken, nothing written): its state, and the health its last
checkpoint recorded in status.json (health.py: resident memory now and at its peak, bytes
written against the dry run's estimate, steps per second, neighbour-list rebuilds per
period and their share of the wall time, the expected end). For a sweep directory (its
sweep.json) or any directory of run directories: a table, a row per run.

Exit codes: 0 printed, 2 DIR holds no run (nor runs).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .cli import fail, make_parser


def parse(argv):
    p = make_parser(
        "taichi_dem.apps.status", "status",
        "A run directory's state and its health at the last checkpoint (memory, disk against\n"
        "the estimate, steps/s, neighbour-list rebuilds, expected end), read from its\n"
        "status.json; for a sweep directory, or a directory of run directories, a table of\n"
        "every run.",
        examples=[("runs/quick_baseline", "one run: its state and health, a line per measure"),
                  ("runs/sweeps/tube_diameter_quick", "a sweep: a row per run, in sweep.json's order"),
                  ("runs/quick_baseline --json", "status.json as it is, with the state a reader should see")],
        exit_codes=[(0, "printed"), (2, "the directory holds no run, nor run directories")])
    p.add_argument("dir", type=Path, help="a run directory, a sweep directory, or a directory of run directories")
    p.add_argument("--json", action="store_true", help="the status.json of each run (with `seen`: the state as "
                                                       "read now, a dead process's run `stopped`) as JSON")
    return p.parse_args(argv)


def read(run_dir: Path) -> dict:
    """status.json of ``run_dir`` (empty if none; ``unreadable`` if damaged) with ``seen``,
    the state a reader should see (rundir.run_state)."""
    from ..recording.atomic import DamagedFile
    from ..recording.rundir import read_status, run_state

    try:
        status = read_status(run_dir) or {}
    except DamagedFile as err:
        status = {"unreadable": str(err)}
    return {**status, "seen": run_state(run_dir)}


def is_run(path: Path) -> bool:
    return path.is_dir() and any((path / name).exists() for name in ("status.json", "spec.json", "run.lock"))


def runs_of(directory: Path) -> list[tuple[str, Path, str]]:
    """(run id, run directory, axis values) of a sweep directory (sweep.json's order) or of
    a directory's run directories (by name)."""
    index = directory / "sweep.json"
    if index.exists():
        try:
            runs = json.loads(index.read_text())["runs"]
            return [(r["run_id"], directory / r["run_id"], ", ".join(f"{k}={v}" for k, v in r.get("point", {}).items()))
                    for r in runs]
        except (OSError, ValueError, KeyError, TypeError):
            pass  # a damaged index: the directories themselves
    return [(p.name, p, "") for p in sorted(directory.iterdir()) if is_run(p)]


def _short(n) -> str:
    from .cost import size

    return "-" if n is None else size(n)


def one(run_dir: Path, status: dict) -> list[str]:
    """The lines for one run."""
    from .cost import duration
    from .health import lines

    seen = status["seen"]
    head = f"{run_dir}: {seen}"
    h = status.get("health")
    if "progress" in status and seen == "running":
        head += f", {100 * status['progress']:.0f} % of the samples"
    if status.get("phase") and seen == "running":
        head += f" (phase: {status['phase']})"
    out = [head]
    if status.get("updated"):
        out.append(f"status.json updated {status['updated']}")
    if status.get("waiting_for"):
        out.append(f"waiting for {status['waiting_for']}")
    if status.get("reason"):
        out.append(f"reason: {status['reason']}")
    if status.get("unreadable"):
        out.append(f"status.json: {status['unreadable']}")
    if h:
        out.append(f"health at sample {h['sample']} of {h['samples']} (period {h['period']:g} of {h['periods']:g}), "
                   f"{h['at']}:")
        out += ["  " + text for text in lines(h)]
    elif seen in ("running", "complete", "interrupted", "failed"):
        out.append("no health record: none written yet (the first checkpoint writes one), or the run was made "
                   "before taichi_dem recorded it")
    if h and h.get("remaining_s") is not None and seen.startswith("stopped"):
        out.append(f"(the expected end assumed the run went on; {duration(h['remaining_s'])} remained)")
    return out


def table(rows: list[tuple[str, str, dict]]) -> list[str]:
    """A row per run: id, axis values, state, period, RSS now and peak, disk written against
    the estimate by then, steps/s, rebuilds per period (share of the wall time), expected end."""
    head = ("run", "point", "state", "period", "RSS", "peak RSS", "written / estimated", "steps/s",
            "rebuilds/period", "expected end")
    body = []
    for run_id, point, st in rows:
        h = st.get("health") or {}
        seen = st["seen"].split(" (")[0]
        shown = seen
        if seen == "running" and st.get("waiting_for"):
            shown = f"running: waiting for {st['waiting_for'].split(' on host')[0]}'s pour"
        elif seen == "running" and st.get("phase") == "filling":
            shown = "running: filling"
        period = f"{h['period']:g}/{h['periods']:g}" if h else "-"
        written = (f"{_short(h['written_bytes'] - h['compressed_bytes'])} / {_short(h['estimated_bytes_now'])}"
                   if h else "-")
        rate = "-" if h.get("steps_per_s") is None else f"{h['steps_per_s']:.0f}"
        rebuilds = ("-" if h.get("rebuilds_per_period") is None else
                    f"{h['rebuilds_per_period']:.1f} ({100 * (h.get('rebuild_share') or 0):.1f} %)")
        end = ("-" if not h else "done" if h["sample"] >= h["samples"] else
               "-" if seen != "running" else h.get("expected_end") or "-")
        body.append((run_id, point or "-", shown, period, _short(h.get("rss_bytes")), _short(h.get("peak_rss_bytes")),
                     written, rate, rebuilds, end))
    widths = [max(len(str(r[i])) for r in [head, *body]) for i in range(len(head))]
    return ["  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip() for r in [head, *body]]


def main(argv=None) -> int:
    args = parse(argv)
    directory = args.dir
    if not directory.is_dir():
        fail(f"{directory}: no such directory")
    if is_run(directory) and not (directory / "sweep.json").exists():
        status = read(directory)
        print(json.dumps(status, indent=2) if args.json else "\n".join(one(directory, status)))
        return 0
    runs = runs_of(directory)
    if not runs:
        fail(f"{directory}: holds no run (no status.json, spec.json or run.lock) nor run directories")
    rows = [(run_id, point, read(path) if path.is_dir() else {"seen": "queued"}) for run_id, path, point in runs]
    if args.json:
        print(json.dumps({run_id: st for run_id, _, st in rows}, indent=2))
        return 0
    states = {}
    for _, _, st in rows:
        key = st["seen"].split(" (")[0]
        states[key] = states.get(key, 0) + 1
    print(f"{directory}: {len(rows)} runs (" + ", ".join(f"{n} {k}" for k, n in states.items()) + ")")
    print("\n".join(table(rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
