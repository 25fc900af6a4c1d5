"""`sphlab bench --versus PYTHON`: every scheme's time step here against another install's.

Each case is one shipped config, the other install's copy (so that both read one file and the
older accepts it), run by each install's own ``sphlab run`` in a child process on one thread for
a fixed number of steps with no sample between the first and the last; its figure is the step,
``loop_time_s / n_steps``, compilation, set-up and relaxation left out. Each install first runs
every case once untimed (its compile cache filled); then the two take turns, the order flipped
every round so that neither always runs second. The ratio is this install's median over the
other's. A step counts as no slower while the ratio stays under 1 plus the larger relative
spread (max - min over median) of the two installs' repeats: the bench's resolution here. A
run that does not end ok (a blow-up on a config the newer release changed) leaves its case
out with the status and reason, as a study would.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from . import __version__
from .errors import UserError

CASES = tuple(f"{flow}{scheme}" for flow in ("rayleigh", "taylor_green")
              for scheme in ("", "_wcsph", "_edac", "_tvf", "_projection_isph"))
# Defaults a release changed, set back in the installs from that release on, so that both do
# the same work: (config section, plugin, the older behaviour, the release that changed it).
# 0.8.0: taylor_green starts from a relaxed glass (the jittered lattice before); projection
# ISPH corrects with the difference gradient and moves by the midpoint rule (the symmetric
# gradient and the first-order move before).
SET_BACK = (("scene", "taylor_green", ("scene.start=lattice",), (0, 8)),
            ("scheme", "projection_isph",
             ("scheme.gradient=symmetric", "scheme.position_update=euler"), (0, 8)))
RUN = "import sys; from sphlab.cli import main; sys.exit(main(sys.argv[1:]))"
ASK = ("import sphlab; from sphlab.shipped import folder; "
       "print(sphlab.__version__); print(folder('configs')); print(sphlab.__file__)")


def describe(python: str) -> tuple[str, Path]:
    """The other install's version and its shipped configs' folder."""
    try:  # run from the root, not the current folder, which `-c` would put first on sys.path
        done = subprocess.run([python, "-c", ASK], capture_output=True, text=True, timeout=120,
                              cwd="/")
    except OSError as exc:
        raise UserError(f"--versus {python}: cannot run it: {exc.strerror}") from None
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise UserError(f"--versus {python}: no sphlab to compare with there ({last})")
    version, configs, source = done.stdout.split()
    from . import __file__ as ours

    if Path(source).resolve() == Path(ours).resolve():
        raise UserError(f"--versus {python}: its sphlab is this one ({Path(ours).parent})")
    return version, Path(configs)


def run_args(config: Path, steps: int, release: tuple) -> list[str]:
    """`sphlab run` arguments for ``steps`` steps of ``config`` at its own dt, sampled only at
    the start and the end, for an install of version ``release``."""
    data = yaml.safe_load(config.read_text())
    t_end = steps * float(data["scheme"]["dt"])
    args = ["run", str(config), "--set", f"run.t_end={t_end!r}",
            "--set", f"run.sample_every={t_end!r}"]
    for section, name, older, since in SET_BACK:
        if data.get(section, {}).get("name") == name and release >= since:
            args += [a for key in older if key.split("=")[0] not in _given(data)
                     for a in ("--set", key)]
    return args


def _given(data: dict) -> set:
    """The dotted keys a config sets (a setting it gives is kept, not set back)."""
    return {f"{sec}.{k}" for sec, body in data.items() if isinstance(body, dict) for k in body}


def release(version: str) -> tuple:
    return tuple(int(p) for p in version.split(".")[:2] if p.isdigit())


def step_time(python: str, args: list[str], work: Path) -> float | str:
    """Seconds per step of one `sphlab run` under ``python``, on one thread, or why not."""
    out = Path(tempfile.mkdtemp(dir=work))
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    done = subprocess.run([python, "-c", RUN, *args, "--out", str(out)], env=env, cwd=work,
                          capture_output=True, text=True, timeout=1800)
    metrics = out / "metrics.json"
    if done.returncode != 0 or not metrics.is_file():
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise UserError(f"--versus: {python} {' '.join(args[:2])} failed: {last}")
    m = json.loads(metrics.read_text())
    if m.get("status") != "ok":
        return f"{m.get('status')}: {m.get('status_reason', '')}"
    return m["loop_time_s"] / m["n_steps"]


def summary(case: str, here: list[float], there: list[float]) -> dict:
    """The medians, their ratio and the verdict of one case's repeats."""
    here, there = [t for t in here if t == t], [t for t in there if t == t]  # NaN: not ok
    if not here or not there:
        return {"case": case, "left_out": "a timed repeat did not end ok"}

    def spread(v):
        return (max(v) - min(v)) / statistics.median(v)
    ratio = statistics.median(here) / statistics.median(there)
    resolution = max(spread(here), spread(there))
    return {"case": case, "here_s": statistics.median(here), "there_s": statistics.median(there),
            "ratio": ratio, "resolution": resolution, "no_slower": ratio <= 1 + resolution,
            "here_all_s": here, "there_all_s": there}


def compare(python: str, cases, steps: int, repeats: int, configs: Path, progress=print,
            here: str = sys.executable, there: tuple = (0,)) -> list:
    """One row per case: the two installs' step times, or why a case was left out."""
    rows, jobs = [], []
    with tempfile.TemporaryDirectory(prefix="sphlab-versus-") as tmp:
        work = Path(tmp)
        for case in cases:
            config = configs / f"{case}.yaml"
            if not config.is_file():
                rows.append({"case": case, "left_out": "not shipped by the other install"})
                continue
            sides = ((here, run_args(config, steps, release(__version__))),
                     (python, run_args(config, steps, there)))
            # every cache filled before anything is timed; a run not ok leaves its case out
            why = [t for t in (step_time(py, args, work) for py, args in sides)
                   if isinstance(t, str)]
            if why:
                rows.append({"case": case, "left_out": why[0]})
            else:
                jobs.append((case, sides))
            progress(f"{case}: compiled in both" if not why else f"{case}: left out, {why[0]}")
        times = {case: ([], []) for case, _ in jobs}
        for rnd in range(repeats):
            for case, sides in jobs:
                for side in ((0, 1) if rnd % 2 == 0 else (1, 0)):
                    t = step_time(*sides[side], work)
                    times[case][side].append(t if not isinstance(t, str) else float("nan"))
            progress(f"round {rnd + 1}/{repeats} done")
    rows += [summary(case, *times[case]) for case, _ in jobs]
    order = {c: k for k, c in enumerate(cases)}
    return sorted(rows, key=lambda r: order[r["case"]])


def versus_main(python: str, quick: bool, out: Path | None) -> int:
    version, configs = describe(python)
    steps, repeats = (100, 3) if quick else (400, 5)
    print(f"sphlab bench --versus: {__version__} (here) against {version} ({python}), "
          f"{steps} steps per run, {repeats} alternating repeats, 1 thread; the other "
          f"install's configs ({configs})", file=sys.stderr)
    rows = compare(python, CASES, steps, repeats, configs,
                   progress=lambda s: print(s, file=sys.stderr), there=release(version))
    print(f"| config | {__version__} ms/step | {version} ms/step | ratio | resolution | "
          "no slower |\n| --- | ---: | ---: | ---: | ---: | --- |")
    for r in rows:
        if "left_out" in r:
            print(f"| {r['case']} | left out: {r['left_out']} | | | | |")
            continue
        print(f"| {r['case']} | {1e3 * r['here_s']:.3f} | {1e3 * r['there_s']:.3f} | "
              f"{r['ratio']:.3f} | {r['resolution']:.3f} | "
              f"{'yes' if r['no_slower'] else 'NO'} |")
    if out is not None:
        out.write_text(json.dumps({"here": __version__, "there": version, "steps": steps,
                                   "cases": rows}, indent=1) + "\n")
    return 0
