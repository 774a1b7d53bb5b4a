"""``hrc-drake campaign``: run a campaign spec on Dask and write its report.

    hrc-drake campaign spec.yaml [--scheduler ADDRESS] [--workers N] [--output DIR]
                                 [--draws N] [--duration S]

Without ``--scheduler`` a ``LocalCluster`` runs the tasks, ``--workers`` processes (default
one per core); with it, the cluster of that scheduler (``tcp://host:8786``), whose workers
need ``hrc_drake`` installed. Writes ``runs.csv`` (a row per (draw, law)), ``report.md``,
the histograms and ``worst/`` into ``--output`` (default ``outputs/campaigns/<name>/``); a
rerun into the same folder runs only what is not finished there.
"""

import argparse
import sys
from pathlib import Path

from hrc_drake.campaign.spec import load_campaign


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="campaign spec YAML file (e.g. models/campaigns/"
                                     "case_study.yaml)")
    parser.add_argument("--scheduler", default=None,
                        help="address of a Dask scheduler (default: a LocalCluster here)")
    parser.add_argument("--workers", type=int, default=None,
                        help="LocalCluster worker processes (default: one per core)")
    parser.add_argument("--output", default=None,
                        help="output folder (default outputs/campaigns/<name>/)")
    parser.add_argument("--draws", type=int, default=None, help="override the spec's draws")
    parser.add_argument("--duration", type=float, default=None,
                        help="override the spec's simulated seconds per draw")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    from hrc_drake.campaign.report import write_report
    from hrc_drake.campaign.runner import run_campaign

    try:
        spec = load_campaign(args.spec)
        if args.draws is not None:
            spec.draws = args.draws
        if args.duration is not None:
            spec.duration = args.duration
        spec.validate()
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers must be >= 1, got {args.workers}")
        output = Path(args.output) if args.output else Path("outputs") / "campaigns" / spec.name
        run = run_campaign(spec, output, args.scheduler, args.workers,
                           progress=not args.no_progress)
    except (ValueError, FileNotFoundError, OSError) as error:
        print(f"hrc-drake campaign: {error}", file=sys.stderr)
        return 2
    paths = write_report(spec, run["rows"], output)
    print(paths["report"].read_text(), end="")
    print(f"outputs in {output.resolve()}/")
    errors = sum(row["status"] != "ok" for row in run["rows"])
    return 1 if errors else 0
