"""The campaign compared with the paper (docs/validation.md), from the statistics kept in
validation/results/ (validation/collect.py):

    python validation/compare.py [--check]

- writes the runs' table and the table of the paper's Section 5 statements
  (fluidbed.report.paper) into docs/validation.md, between its two markers;
- draws the runs side by side as the paper does (fluidbed.report.compare_runs) into
  validation/results/comparison/.

--check: write nothing; exit 1 when docs/validation.md is not what the statistics give.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
DOC = HERE.parent / "docs" / "validation.md"
BEGIN = "<!-- begin: validation/compare.py writes the tables below -->"
END = "<!-- end: validation/compare.py -->"


def result_dirs(results: Path = HERE / "results") -> list[Path]:
    """The kept runs: folders of results/ with a case."""
    return sorted(p for p in results.iterdir() if (p / "case.toml").is_file())


def with_tables(document: str, tables: str) -> str:
    if BEGIN not in document or END not in document:
        raise ValueError(f"{DOC}: the markers {BEGIN!r} and {END!r} are missing")
    head, rest = document.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{tables}{END}{tail}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="only check docs/validation.md")
    args = parser.parse_args(argv)
    from fluidbed.report import compare_runs
    from fluidbed.report.paper import paper_table, statistics_start

    runs = result_dirs()
    document = DOC.read_text()
    updated = with_tables(document, paper_table(runs))
    if args.check:
        if updated != document:
            print(f"{DOC} differs from the tables of validation/results/: run validation/compare.py")
            return 1
        return 0
    DOC.write_text(updated)
    start = max((statistics_start(r) for r in runs), default=0.0)
    print(compare_runs(runs, HERE / "results" / "comparison", start_time=start))
    return 0


if __name__ == "__main__":
    sys.exit(main())
