"""``sphlab study`` and ``sphlab report`` (the argparse definitions live in sphlab/cli.py)."""

from __future__ import annotations

import shlex
import signal
import sys


def study_main(args) -> int:
    """Run (or resume) a study; exit 1 when results.csv holds a failed run (a bug), else 0;
    interrupted by a signal, 128 + its number (130 for SIGINT, 143 for SIGTERM)."""
    from .runner import run_study

    command = "sphlab " + " ".join(shlex.quote(a) for a in sys.argv[1:]) \
        if sys.argv and sys.argv[0].endswith("sphlab") else f"sphlab study {args.study}"
    try:
        res = run_study(args.study, out=args.out, executor=args.executor, workers=args.workers,
                        scheduler=args.scheduler, cli_set=args.set or [],
                        progress=not args.no_progress, command=command, force=args.force,
                        max_runs=getattr(args, "max_runs", None),
                        cluster=getattr(args, "cluster", None))
    except KeyboardInterrupt as exc:  # the runner has stopped its workers
        if not getattr(exc, "told", False):  # before or after the runs: nothing to say but this
            print("interrupted", file=sys.stderr)
        return 128 + getattr(exc, "signum", signal.SIGINT)
    c = res.counts
    print(f"{res.runs} runs ({res.already} done already; now {c.get('ok', 0)} ok, "
          f"{c.get('decoupled', 0)} decoupled, {c.get('unstable', 0)} unstable, "
          f"{c.get('failed', 0)} failed) in {res.seconds:.1f} s\n"
          f"{res.out / 'results.csv'}\n{res.out / 'report.md'}")
    if res.table.get("failed"):
        print(f"{res.table['failed']} failed run(s): see the reasons in {res.out / 'report.md'}; "
              f"to run one again, delete its directory {res.out / 'runs'}/<run_id>",
              file=sys.stderr)
        return 1
    return 0


def report_main(args) -> int:
    if args.compare:
        from .compare import compare_main

        print(compare_main(*args.compare, metrics=args.metrics, rtol=args.rtol, csv=args.csv))
        return 0
    from .runner import rebuild_report

    path = rebuild_report(args.dir)
    print(path)
    return 0
