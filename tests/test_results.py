"""The committed digests (results/) re-make the numbers the docs quote: each run's row of
``analysis.ensemble``'s per-realization table, made from its digest, has the measures
(grains in the tube at t = 0 and at the window, inventory rise, bed loss, rise, rise at the
lowest point, H_c above the tube's end at rest) that the page quoting the run writes. A
change to the measures, to the loading of a run or to a digest that moved a quoted number
fails here. Cost columns (wall time, rates) and "periods done" are the run's own and are not
compared: a run may be a rerun or a continuation of the one the page names."""

from pathlib import Path

import pytest

from analysis.ensemble import load_cases, markdown_tables

ROOT = Path(__file__).resolve().parents[1]
MEASURES = slice(3, 10)  # the cells after case, run, periods done, up to H_c - z_rest

# (page, case label and run as the page writes them, digest, periods FIRST LAST)
QUOTED = [
    ("docs/figures/wide_silo_controls.md", "periodic lateral boundaries, twice the side", "W_periodic_twice_s0",
     "W_periodic_twice_s0", (16, 20)),
    ("docs/figures/wide_silo_controls.md", "baseline", "W_baseline_s0", "W_baseline_s0_70", (16, 20)),
    ("docs/figures/wide_silo_controls.md", "side wall + floor frictionless", "W_side_floor_s0", "W_side_floor_s0",
     (16, 20)),
    ("docs/figures/wide_silo_controls.md", "baseline", "W_baseline_s1", "W_baseline_s1", (16, 20)),
    ("docs/figures/wide_silo_controls.md", "side wall + floor frictionless", "W_side_floor_s1", "W_side_floor_s1",
     (16, 20)),
    ("docs/figures/ladder.md", "baseline, tube/d 8", "L1mm_baseline_s0", "L1mm_baseline_s0", (16, 20)),
    ("docs/figures/ladder.md", "baseline, tube/d 8", "L1mm_baseline_s1", "L1mm_baseline_s1", (16, 20)),
    ("docs/figures/ladder.md", "side wall + floor frictionless, tube/d 8", "L1mm_side_floor_s0", "L1mm_side_floor_s0",
     (16, 20)),
    ("docs/figures/ladder.md", "side wall + floor frictionless, tube/d 8", "L1mm_side_floor_s1", "L1mm_side_floor_s1",
     (16, 20)),
    ("docs/figures/ladder.md", "baseline, tube/d 9.41", "L0p85mm_baseline_s0", "L0p85mm_baseline_s0", (16, 20)),
    ("docs/figures/ladder.md", "side wall + floor frictionless, tube/d 9.41", "L0p85mm_side_floor_s0",
     "L0p85mm_side_floor_s0", (16, 20)),
]


def cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def quoted_row(text: str, label: str, run: str) -> list[str]:
    rows = [cells(line) for line in text.splitlines() if line.startswith(f"| {label} | {run} |")]
    assert len(rows) == 1, f"the page has {len(rows)} rows for {label} / {run}"
    return rows[0]


@pytest.mark.parametrize("page, label, run, digest, window", QUOTED, ids=[q[3] for q in QUOTED])
def test_a_digest_remakes_the_measures_its_page_quotes(page, label, run, digest, window):
    tables = markdown_tables(load_cases([f"{label}={ROOT / 'results' / digest}"]), *window)
    made = quoted_row(tables, label, digest)
    assert int(made[2]) >= window[1]
    assert made[MEASURES] == quoted_row((ROOT / page).read_text(), label, run)[MEASURES]


def test_every_digest_is_listed_in_the_results_page():
    listed = (ROOT / "results" / "README.md").read_text()
    for d in sorted(p for p in (ROOT / "results").iterdir() if p.is_dir()):
        assert f"`{d.name}`" in listed, f"results/{d.name} is not in results/README.md"


def test_the_paper_size_page_is_remade_from_its_digest():
    """docs/figures/paper_size.md's per-period table, cost and stages are those its digest gives."""
    from analysis.load import load_run
    from analysis.run_page import page

    text = (ROOT / "docs" / "figures" / "paper_size.md").read_text()
    made = page(load_run(ROOT / "results" / "paper_size_s0")).split("### Per period")[1].strip()
    assert made == text.split("\n### Per period")[1].split("\n### Figures")[0].strip()
    control = ROOT / "results" / "paper_size_frictionless_s0"
    if control.exists():  # its section, its headings one level down
        made = page(load_run(control)).split("### Per period")[1].strip().replace("\n### ", "\n#### ")
        assert made == text.split("\n#### Per period")[1].split("\n#### Figures")[0].strip()


def period_by_period(text: str, role: str = "baseline") -> str:
    """The Markdown table after 'Period by period (ROLE):' (up to the next role's, where there is one)."""
    table = text.split(f"Period by period ({role}):")[1].split("Period by period (")[0]
    return "\n".join(line for line in table.strip().splitlines() if line.startswith("|"))


def test_the_paper_size_page_sets_its_periods_against_the_ladder_as_the_digests_give_them(capsys):
    """The page's period-by-period table is what its own analysis.ladder command prints from
    the committed digests (the command read from the page, without its figure)."""
    import shlex

    from analysis import ladder

    text = (ROOT / "docs" / "figures" / "paper_size.md").read_text()
    command = next(line.split("python -m analysis.ladder ")[1] for line in text.splitlines()
                   if line.startswith("    python -m analysis.ladder "))
    args = shlex.split(command)
    del args[args.index("--period-figure"):args.index("--period-figure") + 2]
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(ROOT)
        assert ladder.main(args) == 0
    out = capsys.readouterr().out
    for role in ("baseline", "control"):
        made = period_by_period(out, role)
        assert made.count("\n") >= 2 and made == period_by_period(text, role)


@pytest.mark.parametrize("role", ["baseline", "control"])
def test_the_results_page_quotes_the_paper_size_runs_periods_as_its_page_gives_them(role):
    """docs/RESULTS.md's period-by-period tables of the paper-size run and of its control are
    the ones its page (docs/figures/paper_size.md, remade from the digests by
    make_paper_size_page.sh) prints."""
    page = (ROOT / "docs" / "figures" / "paper_size.md").read_text()
    assert f"Period by period ({role}):" in page, f"the page has no {role} table (make_paper_size_page.sh)"
    table = period_by_period(page, role)
    assert table.count("\n") >= 2 and table in (ROOT / "docs" / "RESULTS.md").read_text()


def test_the_results_page_judges_every_control_as_its_digest_gives():
    """docs/RESULTS.md's table of every control's verdict (MODEL.md §7) is what
    analysis.verdict prints from every digest in results/: a control digest added, or a
    verdict moved, fails here until the page is remade."""
    from analysis.verdict import markdown, table

    made = markdown(table(p for p in (ROOT / "results").iterdir() if p.is_dir()))
    assert made.count("\n") >= 3 and made in (ROOT / "docs" / "RESULTS.md").read_text()
