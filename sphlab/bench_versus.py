"""`sphlab bench --versus PYTHON`: every scheme's time step here against another install's.

Each case is one shipped config, the other install's copy (so that both read one file and the
older accepts it), run by each install's own ``sphlab run`` in a child process on one thread for
a fixed number of steps with no sample between the first and the last; its figure is the step,
``loop_time_s / n_steps`` (compilation, set-up and relaxation left out; the last sample's probes,
inside the loop in every release, spread over the steps). Each install first runs
every case once untimed (its compile cache filled); then the two take turns, the order flipped
every round so that neither always runs second. The two runs of a round make a pair; the ratio
is the median of the pairs' ratios (this install over the other), with the notch of a box plot
(median +- 1.58 IQR / sqrt(n); McGill, Tukey & Larsen 1978) as its 95 % interval, since on a
shared machine one run can be far off the next. A step is slower only when the whole interval
lies above 1. A run that does not end ok (a blow-up on a config the newer release changed)
leaves its case out with the status and reason, as a study would.
"""

from __future__ import annotations

import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from . import __file__ as ours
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
    version, configs, source = done.stdout.splitlines()[-3:]
    if Path(source).resolve() == Path(ours).resolve():
        raise UserError(f"--versus {python}: its sphlab is this one ({Path(ours).parent})")
    return version, Path(configs)


def run_args(config: Path, steps: int, release: tuple) -> list[str]:
    """`sphlab run` arguments for ``steps`` steps of ``config`` at its own dt, sampled only at
    the start and the end, for an install of version ``release``; ValueError without a dt."""
    data = yaml.safe_load(config.read_text())
    scheme = data.get("scheme") if isinstance(data, dict) else None
    if not isinstance(scheme, dict) or not isinstance(scheme.get("dt"), (int, float)):
        raise ValueError("no scheme.dt in its config")
    t_end = steps * float(scheme["dt"])
    args = ["run", str(config), "--set", f"run.t_end={t_end!r}",
            "--set", f"run.sample_every={t_end!r}"]
    for section, name, older, since in SET_BACK:
        body = data.get(section)
        if isinstance(body, dict) and body.get("name") == name and release >= since:
            args += [a for key in older if key.split("=")[0] not in _given(data)
                     for a in ("--set", key)]
    return args


def _given(data: dict) -> set:
    """The dotted keys a config sets (a setting it gives is kept, not set back)."""
    return {f"{sec}.{k}" for sec, body in data.items() if isinstance(body, dict) for k in body}


def release(version: str) -> tuple:
    """(major, minor) of a version string: 0.8.0rc1 -> (0, 8)."""
    m = re.match(r"v?(\d+)\.(\d+)", version)
    if m is None:
        raise UserError(f"--versus: cannot read the version {version!r}")
    return int(m[1]), int(m[2])


def step_time(python: str, args: list[str], work: Path) -> float | str:
    """Seconds per step of one `sphlab run` under ``python``, on one thread, or why not."""
    out = Path(tempfile.mkdtemp(dir=work))
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    done = subprocess.run([python, "-c", RUN, *args, "--out", str(out)], env=env, cwd=work,
                          capture_output=True, text=True, timeout=1800)
    metrics = out / "metrics.json"
    last = (done.stderr.strip().splitlines() or ["no output"])[-1]
    if done.returncode == 2 and not metrics.is_file():  # sphlab's one-line refusal of the config
        return f"refused: {last}"
    if not metrics.is_file():
        raise UserError(f"--versus: {python} {' '.join(args[:2])} failed: {last}")
    m = json.loads(metrics.read_text())  # a failed run writes its metrics and exits 1
    if m.get("status") != "ok":
        return f"{m.get('status')}: {m.get('status_reason', '')}"
    return m["loop_time_s"] / m["n_steps"]


def summary(case: str, here: list[float], there: list[float]) -> dict:
    """The medians, the paired ratio with its 95 % interval and the verdict of one case."""
    pairs = [(a, b) for a, b in zip(here, there) if a == a and b == b]  # NaN: a run not ok
    if not pairs:
        return {"case": case, "left_out": "a timed repeat did not end ok"}
    q1, ratio, q3 = np.percentile([a / b for a, b in pairs], [25, 50, 75])
    half = 1.58 * (q3 - q1) / math.sqrt(len(pairs))
    return {"case": case, "here_s": statistics.median(a for a, _ in pairs),
            "there_s": statistics.median(b for _, b in pairs), "ratio": float(ratio),
            "interval": [float(ratio - half), float(ratio + half)],
            "no_slower": bool(ratio - half <= 1), "pairs": len(pairs),
            "here_all_s": [t if t == t else None for t in here],  # None: not ok (JSON has no NaN)
            "there_all_s": [t if t == t else None for t in there]}


def compare(python: str, cases, steps: int, repeats: int, configs: Path, progress=print,
            here: str = sys.executable, mine: tuple = release(__version__),
            there: tuple = (0, 0)) -> list:
    """One row per case: the two installs' step times, or why a case was left out; ``mine``
    and ``there``: the two installs' (major, minor)."""
    rows, jobs = [], []
    with tempfile.TemporaryDirectory(prefix="sphlab-versus-") as tmp:
        work = Path(tmp)
        for case in cases:
            config = configs / f"{case}.yaml"
            if not config.is_file():
                rows.append({"case": case, "left_out": "not shipped by the other install"})
                continue
            try:
                sides = ((here, run_args(config, steps, mine)),
                         (python, run_args(config, steps, there)))
            except ValueError as exc:
                rows.append({"case": case, "left_out": str(exc)})
                continue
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
    if os.sep in python:  # the children run elsewhere, where a relative path means nothing
        python = os.path.abspath(python)
    version, configs = describe(python)
    steps, repeats = (100, 3) if quick else (1000, 7)
    print(f"sphlab bench --versus: {__version__} (here) against {version} ({python}), "
          f"{steps} steps per run, {repeats} alternating repeats, 1 thread; the other "
          f"install's configs ({configs})", file=sys.stderr)
    rows = compare(python, CASES, steps, repeats, configs,
                   progress=lambda s: print(s, file=sys.stderr), there=release(version))
    print(f"| config | {__version__} ms/step | {version} ms/step | ratio (paired median) | "
          "95 % interval | no slower |\n| --- | ---: | ---: | ---: | --- | --- |")
    for r in rows:
        if "left_out" in r:
            print(f"| {r['case']} | left out: {r['left_out']} | | | | |")
            continue
        print(f"| {r['case']} | {1e3 * r['here_s']:.3f} | {1e3 * r['there_s']:.3f} | "
              f"{r['ratio']:.3f} | {r['interval'][0]:.3f}-{r['interval'][1]:.3f} | "
              f"{'yes' if r['no_slower'] else 'NO'} |")
    if out is not None:
        out.write_text(json.dumps({"here": __version__, "there": version, "steps": steps,
                                   "cases": rows}, indent=1) + "\n")
    return 0
