"""The committed digests (results/) re-make the rows the docs quote: each table row below,
made by ``analysis.ensemble`` from a digest, stands verbatim in the page that quotes it. A
change to the measures, to the loading of a run or to a digest that moved a quoted number
fails here."""

from pathlib import Path

import pytest

from analysis.ensemble import load_cases, markdown_tables

ROOT = Path(__file__).resolve().parents[1]

# (page, case label as the page writes it, digest, periods FIRST LAST)
QUOTED = [
    ("docs/figures/wide_silo_controls.md", "periodic lateral boundaries, twice the side", "W_periodic_twice_s0", (16, 20)),
]


@pytest.mark.parametrize("page, label, digest, window", QUOTED, ids=[q[2] for q in QUOTED])
def test_a_digest_remakes_the_rows_its_page_quotes(page, label, digest, window):
    tables = markdown_tables(load_cases([f"{label}={ROOT / 'results' / digest}"]), *window)
    rows = [line for line in tables.splitlines() if line.startswith(f"| {label} |")]
    assert len(rows) == 2  # the case row and the realization's row
    text = (ROOT / page).read_text()
    for row in rows:
        assert row in text, f"{page} does not quote {row}"


def test_every_digest_is_listed_in_the_results_page():
    listed = (ROOT / "results" / "README.md").read_text()
    for d in sorted(p for p in (ROOT / "results").iterdir() if p.is_dir()):
        assert f"`{d.name}`" in listed, f"results/{d.name} is not in results/README.md"
