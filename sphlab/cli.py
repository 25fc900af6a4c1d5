"""The `sphlab` command: run | study | report | validate | plugins | bench | cache.

A user's mistake (UserError) prints one line per problem and exits 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import textwrap

from . import __version__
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
    from .run import assemble

    problems = []
    for path in args.configs:
        try:
            study = _is_study(path)
        except UserError as exc:  # unreadable as either kind: say so and check the others
            problems.extend(exc.problems)
            continue
        if study:
            problems.extend(_validate_study(path, args))
            continue
        try:
            cfg = load_config(path, args.set or [])
            assemble(cfg)  # the plugins against each other, as `sphlab run` checks them
        except UserError as exc:
            problems.extend(p if p.startswith(str(path)) else f"{path}: {p}" for p in exc.problems)
            continue
        if not args.quiet:
            print(f"# {path}: valid; resolved:")
            print(dump_yaml(cfg))
    if problems:
        raise UserError(problems)
    return 0


def _cmd_run(args) -> int:
    """Check everything the user gave (config, plugins together, --out) before running."""
    from pathlib import Path

    from .config import load_config, to_dict
    from .run import assemble, run_to_dir
    from .study.layout import RUN_OUTPUTS

    def here(exc):  # problems from the plugins name the key, not the file: add it
        return UserError([p if p.startswith(args.config) else f"{args.config}: {p}"
                          for p in exc.problems])

    cfg = load_config(args.config, args.set or [])
    try:
        assemble(cfg)
    except UserError as exc:
        raise here(exc) from None
    out, config = Path(args.out), to_dict(cfg)
    _check_out(out)
    if out.is_dir() and not args.force:
        _refuse_foreign_results(out, config)
    if (out / "config.yaml").is_file():  # a run directory: a killed run's temporaries go now
        from .study.layout import clean_temporaries

        clean_temporaries(out)
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {out}: cannot create the directory: {exc.strerror}") from None
    # A previous run's files that this run may not rewrite must not pass for its own; only
    # sphlab's own file names, and only in a run directory (it has config.yaml).
    for pattern in RUN_OUTPUTS if (out / "config.yaml").is_file() else ():
        for old in out.glob(pattern):
            old.unlink()
    try:
        metrics = run_to_dir(cfg, out, progress=not args.no_progress)
    except UserError as exc:  # a check that needs the built scene (e.g. a scheme's dt bound)
        if created and not any(out.iterdir()):
            out.rmdir()
        raise here(exc) from None
    print(json.dumps({k: metrics.get(k) for k in (
        "status", "status_reason", "n_particles", "n_steps", "loop_time_s", "wall_time_s",
        "particle_steps_per_s", "nu_eff_ratio", "nu_eff_ratio_fixed_offset", "wall_offset",
        "nu_flux_ratio", "nu_delta_ratio", "nu_num", "velocity_retention",
        "amplitude_loss_early") if k in metrics}, indent=2))
    print(f"every metric: {out / 'metrics.json'}; what each means: docs/metrics.md",
          file=sys.stderr)
    for warning in metrics.get("warnings", []):  # what this run could not measure
        print(f"warning: {warning}", file=sys.stderr)
    return 0 if metrics.get("status") != "failed" else 1


def _check_out(out) -> None:
    """--out must take a run's files before the run starts, not after it finished (part of
    _cmd_run)."""
    from .study.layout import probe_writable

    probe_writable(out)


def _refuse_foreign_results(out, config: dict) -> None:
    """UserError unless ``out`` is empty or holds a run of this very config (part of _cmd_run)."""
    import yaml

    force = "choose another directory, or pass --force to replace them"
    if (out / "study.json").exists():
        raise UserError(f"--out {out}: holds a study's results (study.json); {force}")
    old = out / "config.yaml"
    if not old.exists():
        if any(out.iterdir()):
            raise UserError(f"--out {out}: is not empty and holds no run (no config.yaml); "
                            f"choose an empty or new directory, or pass --force to write into it")
        return
    try:
        prev = yaml.safe_load(old.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        prev = None
    if prev == config:
        return

    def flat(d, key):
        if not isinstance(d, dict) or not d:
            return {key: d}
        return {k: v for sub, val in d.items()
                for k, v in flat(val, f"{key}.{sub}".lstrip(".")).items()}

    a, b = flat(prev if isinstance(prev, dict) else {}, ""), flat(config, "")
    missing = object()
    keys = sorted(k for k in set(a) | set(b) if k and a.get(k, missing) != b.get(k, missing))
    shown = ", ".join(keys[:4]) + (f" and {len(keys) - 4} more" if len(keys) > 4 else "")
    raise UserError(f"--out {out}: holds another run's results with a different config "
                    f"({shown + ' differ' if shown else 'config.yaml unreadable'}); {force}")


def _is_study(path) -> bool:
    """A study file names a base or cases, which no run config has (part of _cmd_validate).
    Read with the bounded parser: a file that cannot be read is the same one-line error that
    loading it as either kind would give."""
    from .config import load_yaml_node

    data, _ = load_yaml_node(path)
    return isinstance(data, dict) and ("cases" in data or "base" in data)


def _validate_study(path, args) -> list[str]:
    """Every run of the study resolved and checked, as `sphlab study` checks them first."""
    from .study import sweep

    try:
        study, runs = sweep.load(path, args.set or [], max_runs=args.max_runs)
    except UserError as exc:
        return [p if p.startswith(str(path)) else f"{path}: {p}" for p in exc.problems]
    if not args.quiet:
        unique = {r.id for r in runs}
        print(f"# {path}: a valid study '{study.name}': {len(study.cases) or 1} case(s), "
              f"{len(runs)} points, {len(unique)} runs (count them against a results "
              f"directory with 'sphlab study {path} --dry-run')")
    return []


def _study_dry_run(args) -> int:
    """Validate a study and count its runs against its results directory; writes nothing."""
    from collections import Counter
    from pathlib import Path

    from .study import sweep
    from .study.store import Store

    study, runs = sweep.load(args.study, args.set or [], max_runs=args.max_runs)
    out = Path(args.out) if args.out else Path("results") / study.name
    store, unique = Store(out), {r.id: r for r in runs}
    # what the study would run: the missing runs and those whose worker died (Store.to_retry)
    todo = Counter(r.point.case for rid, r in unique.items()
                   if not store.is_complete(rid) or store.to_retry(rid))
    cases = Counter(r.point.case for r in unique.values())
    print(f"study {study.name}: valid; {len(runs)} points, {len(unique)} runs; in {out}: "
          f"{len(unique) - sum(todo.values())} done, {sum(todo.values())} would run")
    for case, n in cases.items():
        print(f"  {case}: {n} runs, {n - todo[case]} done, {todo[case]} would run")
    return 0


def _cmd_copy(args) -> int:
    from pathlib import Path

    from . import shipped

    if args.list:
        for kind in shipped.KINDS:
            print(f"{kind}: {' '.join(shipped.names(kind))}")
        return 0
    for path in shipped.copy_out(args.names, Path(args.to), args.force):
        print(path)
    return 0


def _resolve_shipped(args) -> None:
    """Names of shipped configs and studies (`sphlab run rayleigh`) as their installed files."""
    from . import shipped

    if args.command == "run":
        args.config = shipped.resolve(args.config, "configs")
    elif args.command == "study":
        args.study = shipped.resolve(args.study, "studies")
    elif args.command == "validate":
        args.configs = [shipped.resolve(shipped.resolve(c, "configs"), "studies")
                        for c in args.configs]


def _cmd_study(args) -> int:
    from .study.cli import study_main

    if args.dry_run:
        return _study_dry_run(args)

    return study_main(args)


def _cmd_report(args) -> int:
    from .study.cli import report_main

    if (args.dir is None) == (args.compare is None):
        raise UserError("report: give DIR, or --compare A B (not both)")
    if args.compare is None and (args.metrics or args.csv):
        raise UserError("report: --metrics and --csv go with --compare A B")

    return report_main(args)


def _cmd_bench(args) -> int:
    from .bench import bench_main

    return bench_main(args)


def _cmd_cache(args) -> int:
    from . import cache

    if args.clear:
        print(f"removed {cache.clear()} cached files")
    for line in cache.describe():
        print(line)
    return 0


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n}: needs at least 1")
    return n


def _add_study_scale_options(s) -> None:
    """sphlab study's options for big studies and clusters (issue 17)."""
    s.add_argument("--max-runs", type=_positive, metavar="N",
                   help="run a study of more than 5000 runs (up to N); the cap stops a typo in "
                        "a grid from validating for minutes into a huge study.json")
    s.add_argument("--cluster", metavar="SPEC",
                   help="with --executor dask: start the cluster this YAML spec describes "
                        "(local, or slurm/pbs/sge/lsf/htcondor through dask-jobqueue; "
                        "see docs/cluster.md)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sphlab",
        description="Compare SPH schemes: numerical viscosity, stability and cost.")
    p.add_argument("--version", action="version", version=f"sphlab {__version__}")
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
    s.add_argument("--max-runs", type=_positive, metavar="N",
                   help="a study file: allow up to N runs (as `sphlab study --max-runs`)")
    s.set_defaults(func=_cmd_validate)

    s = sub.add_parser("run", help="run one config and write its results to DIR")
    s.add_argument("config", metavar="CONFIG")
    s.add_argument("--out", required=True, metavar="DIR")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="dotted override, e.g. --set run.t_end=200 (repeatable)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument("--force", action="store_true",
                   help="write into DIR even if it holds another run's (or a study's) results")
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
    s.add_argument("--dry-run", action="store_true",
                   help="validate every run and count what DIR holds and what would run; "
                        "write nothing")
    s.add_argument("--force", action="store_true",
                   help="run in DIR even if it holds another study's (or a run's) results: "
                        "their runs stay, study.json, results.csv and report.md are replaced")
    _add_study_scale_options(s)
    s.set_defaults(func=_cmd_study)

    s = sub.add_parser("report", help="rebuild a study's report and figures from its results, "
                                      "or compare two studies")
    s.add_argument("dir", metavar="DIR", nargs="?")
    s.add_argument("--compare", nargs=2, metavar=("A", "B"),
                   help="what B moved against A, metric by metric per case (study directories "
                        "or results.csv files)")
    s.add_argument("--metrics", type=lambda v: [m for m in v.split(",") if m],
                   help="with --compare: only these metrics (comma-separated; default: all)")
    s.add_argument("--rtol", type=float, default=1e-9,
                   help="with --compare: a relative change up to this is no change")
    s.add_argument("--csv", metavar="FILE", help="with --compare: also write the table here")
    s.set_defaults(func=_cmd_report)

    s = sub.add_parser("bench", help="measure speed against a C reference")
    s.add_argument("--quick", action="store_true", help="small sizes only")
    s.add_argument("--json", metavar="FILE", help="write the cases as JSON")
    s.add_argument("--versus", metavar="PYTHON",
                   help="instead: every scheme's step here against the sphlab installed for "
                        "PYTHON (say an older release's venv), alternating, one thread")
    s.set_defaults(func=_cmd_bench)

    s = sub.add_parser("cache", help="show (or --clear) the compiled-code caches")
    s.add_argument("--clear", action="store_true",
                   help="delete them: the next run compiles afresh (about 10-20 s)")
    s.set_defaults(func=_cmd_cache)

    s = sub.add_parser("copy", help="copy shipped configs and studies out for editing")
    s.add_argument("names", nargs="*", metavar="NAME",
                   help="config or study names (default: all of them)")
    s.add_argument("--to", default=".", metavar="DIR",
                   help="into DIR/configs and DIR/studies (default: the current directory)")
    s.add_argument("--list", action="store_true", help="list the shipped names")
    s.add_argument("--force", action="store_true", help="overwrite files that exist")
    s.set_defaults(func=_cmd_copy)
    _describe(sub)
    return p


# What each subcommand does, at more length than its one-line help, and an example.
DESCRIPTIONS = {
    "plugins": ("List every plugin (kernels, wall models, viscosity, orientations, scenes, "
                "schemes) with its parameters and defaults.", "sphlab plugins --json | less"),
    "validate": ("Check run configs (or study files: every run of the study) without running "
                 "them, and print each config resolved with every default.",
                 "sphlab validate configs/rayleigh.yaml --set kernel.name=elliptic"),
    "run": ("Run one config and write config.yaml, metrics.json (explained in docs/metrics.md), "
            "profiles.csv, timeseries.csv, snapshots/ (ParaView: snapshots.pvd) and figures/ "
            "into DIR. CONFIG is a path or a shipped name (sphlab copy --list).",
            "sphlab run rayleigh --out results/rayleigh --set run.t_end=100"),
    "study": ("Run a sweep of configs in parallel into DIR, resuming what is done, then write "
              "results.csv, report.md and figures. STUDY is a path or a shipped name.",
              "sphlab study quick --dry-run\n  sphlab study studies/paper.yaml --workers 2"),
    "report": ("Rebuild a study's results.csv, report.md and figures from its run directories; "
               "or, with --compare A B, show what B moved against A, metric by metric per "
               "case, runs matched on their case, seed and swept keys.",
               "sphlab report --compare docs/paper results/paper"),
    "bench": ("Measure the steps' speed against a C reference implementation.",
              "sphlab bench --quick"),
    "cache": ("Show numba's compiled-code caches, or delete them.", "sphlab cache --clear"),
    "copy": ("Copy shipped configs and studies into DIR/configs and DIR/studies, to edit "
             "them (a study brings the configs it is based on).",
             "sphlab copy rayleigh quick --to mywork"),
}


def _describe(sub) -> None:
    for name, parser in sub.choices.items():
        text, example = DESCRIPTIONS[name]
        # raw, so that the examples keep their lines: the description is wrapped here
        parser.description = textwrap.fill(text, 79)
        parser.epilog = f"example:\n  {example}"
        parser.formatter_class = argparse.RawDescriptionHelpFormatter


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        _resolve_shipped(args)
        return args.func(args)
    except UserError as exc:
        for line in exc.problems:
            print(f"error: {line}", file=sys.stderr)
        return 2
    except PluginError as exc:
        print(f"plugin error: {exc}", file=sys.stderr)
        return 3
    except PermissionError as exc:  # a file or folder the user may not read: theirs to fix
        print(f"error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `sphlab plugins | head`: the reader left early, which is fine
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
