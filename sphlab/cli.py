"""The `sphlab` command: run | study | report | validate | plugins | bench.

A user's mistake (UserError) prints one line per problem and exits 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys

from .errors import PluginError, UserError


def _cmd_plugins(args) -> int:
    from .registry import describe_params, registries

    regs = registries()
    if args.json:
        out = {fam: {name: {"description": e.cls.description, "origin": e.origin,
                            "params": describe_params(e.cls)}
                     for name, e in sorted(reg.entries.items())}
               for fam, reg in regs.items()}
        print(json.dumps(out, indent=2, default=str))
        return 0
    for family, reg in regs.items():
        print(f"{family}:")
        if not reg.entries:
            print("  (none)")
        for name in reg.names():
            entry = reg.entries[name]
            print(f"  {name:22s} {entry.cls.description}")
            print(f"  {'':22s} from {entry.origin}")
            for p in describe_params(entry.cls):
                helptext = f"  {p['help']}" if p["help"] else ""
                print(f"  {'':22s}   {p['key']}: {p['type']} = {p['default']!r}{helptext}")
    return 0


def _cmd_validate(args) -> int:
    from .config import dump_yaml, load_config

    problems = []
    for path in args.configs:
        try:
            cfg = load_config(path, args.set or [])
        except UserError as exc:
            problems.extend(exc.problems)
            continue
        if not args.quiet:
            print(f"# {path}: valid; resolved:")
            print(dump_yaml(cfg))
    if problems:
        raise UserError(problems)
    return 0


def _cmd_run(args) -> int:
    from .config import load_config
    from .run import run_to_dir

    cfg = load_config(args.config, args.set or [])
    metrics = run_to_dir(cfg, args.out, progress=not args.no_progress)
    print(json.dumps({k: metrics.get(k) for k in (
        "status", "status_reason", "n_particles", "n_steps", "wall_time_s", "compile_time_s",
        "particle_steps_per_s", "nu_eff_ratio", "nu_delta_ratio", "nu_num",
        "velocity_retention") if k in metrics}, indent=2))
    return 0 if metrics.get("status") != "failed" else 1


def _cmd_study(args) -> int:
    from .study.cli import study_main

    return study_main(args)


def _cmd_report(args) -> int:
    from .study.cli import report_main

    return report_main(args)


def _cmd_bench(args) -> int:
    from .bench import bench_main

    return bench_main(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sphlab",
        description="Compare SPH schemes: numerical viscosity, stability and cost.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    s = sub.add_parser("plugins", help="list every registered plugin by family")
    s.add_argument("--json", action="store_true", help="machine-readable output")
    s.set_defaults(func=_cmd_plugins)

    s = sub.add_parser("validate", help="check configs and print them resolved")
    s.add_argument("configs", nargs="+", metavar="CONFIG")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="dotted override, e.g. --set kernel.f=0.6 (repeatable)")
    s.add_argument("-q", "--quiet", action="store_true", help="print only problems")
    s.set_defaults(func=_cmd_validate)

    s = sub.add_parser("run", help="run one config and write its results to DIR")
    s.add_argument("config", metavar="CONFIG")
    s.add_argument("--out", required=True, metavar="DIR")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="dotted override, e.g. --set run.t_end=200 (repeatable)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_run)

    s = sub.add_parser("study", help="run a sweep of configs (resumable) and report it")
    s.add_argument("study", metavar="STUDY")
    s.add_argument("--out", metavar="DIR", help="results directory (default: results/<study name>)")
    s.add_argument("--executor", choices=["local", "dask"], help="override the study's executor")
    s.add_argument("--workers", type=int, help="parallel runs (default: number of cores)")
    s.add_argument("--scheduler", metavar="ADDRESS", help="dask scheduler address")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a key of every run's config (repeatable)")
    s.add_argument("--no-progress", action="store_true")
    s.set_defaults(func=_cmd_study)

    s = sub.add_parser("report", help="rebuild a study's report and figures from its results")
    s.add_argument("dir", metavar="DIR")
    s.set_defaults(func=_cmd_report)

    s = sub.add_parser("bench", help="measure speed against a C reference")
    s.add_argument("--quick", action="store_true", help="small sizes only")
    s.add_argument("--json", metavar="FILE", help="write the cases as JSON")
    s.set_defaults(func=_cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except UserError as exc:
        for line in exc.problems:
            print(f"error: {line}", file=sys.stderr)
        return 2
    except PluginError as exc:
        print(f"plugin error: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
