"""``python -m sbrl.report FIGURE [FIGURE ...] [--profile paper|smoke]``; ``--all`` renders
every figure that has runs. Reads MLflow only; see :mod:`sbrl.report`."""

from __future__ import annotations

import argparse
import logging
import sys

from sbrl.report import REPORTS_DIR, experiment_modules, render


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sbrl.report", description=__doc__)
    parser.add_argument("figures", nargs="*", help="figure ids, e.g. fig-3.1 table-4.1")
    parser.add_argument("--all", action="store_true", help="every figure with runs in MLflow")
    parser.add_argument("--profile", choices=["paper", "smoke"], default=None,
                        help="which runs to use (default: paper if there are any, else smoke)")
    parser.add_argument("--out", default=str(REPORTS_DIR), help="output directory (default: reports/)")
    parser.add_argument("--no-mlflow", action="store_true", help="do not log the report as an MLflow run")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[%(name)s][%(levelname)s] %(message)s")
    for noisy in ("mlflow", "alembic", "matplotlib"):
        logging.getLogger(noisy).setLevel(logging.WARNING)

    figures = list(args.figures) or (list(experiment_modules()) if args.all else [])
    if not figures:
        parser.error("name a figure (e.g. fig-3.1) or pass --all")
    failed = 0
    for figure in figures:
        try:
            render(figure, profile=args.profile, out_dir=args.out, log_to_mlflow=not args.no_mlflow)
        except LookupError as err:
            # --all skips figures that were never run; a named figure must render
            print(f"sbrl.report: {'skip' if args.all else 'error'}: {err}", file=sys.stderr)
            failed += 0 if args.all else 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
