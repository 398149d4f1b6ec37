"""``python -m sbrl.report FIGURE [FIGURE ...] [--profile paper|smoke] [--out DIR]``; ``--all``
renders every figure. A figure is named by its id (``fig-3.1``) or its experiment's name
(``fig_3_1``); an unknown one is an error (one line, exit status 2) before any is rendered.
Reads MLflow only; see :mod:`sbrl.report`. ``--index`` rewrites the index (README.md and
overview.png of the reports directory) from the figures' claims.csv, without the runs. Runs
from a checkout (see :mod:`sbrl`).

Paper reports (the default) go to reports/; a figure with no FINISHED paper runs is not
rendered and its committed report stays as it is (one line says so). Smoke reports go to
outputs/smoke-reports/ and are refused in reports/."""

from __future__ import annotations

import argparse
import logging
import sys

from sbrl import require_checkout
from sbrl.report import (
    PROFILES,
    NoRuns,
    OutDirRefused,
    UnknownFigure,
    _shown,
    experiment_modules,
    figure_id,
    not_rendered_message,
    output_dir,
    render,
    write_index,
)


def main(argv=None) -> int:
    require_checkout("sbrl.report")  # the figures' modules and configs are the checkout's
    parser = argparse.ArgumentParser(prog="python -m sbrl.report", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("figures", nargs="*", help="figure ids, e.g. fig-3.1 table-4.1 (or fig_3_1 table_4_1)")
    parser.add_argument("--all", action="store_true", help="every figure (those without runs are skipped)")
    parser.add_argument("--profile", choices=PROFILES, default="paper",
                        help="which runs to render (default: paper; there is no fallback to smoke)")
    parser.add_argument("--out", default=None,
                        help="output directory (default: reports/ for paper, outputs/smoke-reports/ for smoke; "
                             "a smoke report is never written into reports/)")
    parser.add_argument("--allow-incomplete", action="store_true",
                        help="render a figure whose primary reading lacks some of the text's runs (the report "
                             "says which); without it such a figure is not rendered and its report stays as it is")
    parser.add_argument("--no-mlflow", action="store_true", help="do not log the report as an MLflow run")
    parser.add_argument("--index", action="store_true",
                        help="rewrite the index (README.md, overview.png) of the reports directory from the figures' "
                             "claims.csv, without the runs (after rendering the figures named, if any)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[%(name)s][%(levelname)s] %(message)s")
    for noisy in ("mlflow", "alembic", "matplotlib"):
        logging.getLogger(noisy).setLevel(logging.WARNING)

    try:
        figures = [figure_id(name) for name in args.figures] or (list(experiment_modules()) if args.all else [])
    except UnknownFigure as err:
        print(f"sbrl.report: error: {err}", file=sys.stderr)
        return 2
    if not figures and not args.index:
        parser.error("name a figure (e.g. fig-3.1), pass --all, or --index")
    try:
        out_dir = output_dir(args.profile, args.out)
    except OutDirRefused as err:
        print(f"sbrl.report: error: {err}", file=sys.stderr)
        return 2
    failed = 0
    for figure in figures:
        try:
            render(figure, profile=args.profile, out_dir=out_dir, log_to_mlflow=not args.no_mlflow,
                   allow_incomplete=args.allow_incomplete)
        except NoRuns as err:
            # no paper runs: the committed paper report is the right one, not an error; a
            # named figure without the smoke runs asked for is
            print(f"sbrl.report: {not_rendered_message(err, out_dir)}", file=sys.stderr)
            failed += 0 if (args.all or args.profile == "paper") else 1
        except LookupError as err:
            print(f"sbrl.report: error: {err}", file=sys.stderr)
            failed += 1
    if args.index:
        index = write_index(out_dir, scale=args.profile)
        print(f"sbrl.report: wrote {_shown(index)} from the claims.csv in {_shown(out_dir)}/", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
