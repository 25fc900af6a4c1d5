"""Cluster specs: ``--executor dask`` starting its own cluster, as users have them.

A spec is a small YAML mapping (a file given with ``--cluster``, or ``executor.cluster`` in a
study file)::

    kind: slurm            # local | slurm | pbs | sge | lsf | htcondor
    jobs: 4                # batch jobs to submit (local: worker processes)
    options:               # passed to the dask-jobqueue cluster class as they are
      cores: 1
      processes: 1
      memory: 4GB
      walltime: "02:00:00"
      account: myproject
      job_extra_directives: ["--partition=short"]

``local`` is distributed.LocalCluster; the batch systems are dask-jobqueue's classes
(``pip install 'sphlab[dask]'``). docs/cluster.md has the recipes.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..errors import UserError

# kind -> dask_jobqueue class name
JOBQUEUE = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "sge": "SGECluster",
            "lsf": "LSFCluster", "htcondor": "HTCondorCluster"}


class ClusterSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    # Which cluster: a LocalCluster on this machine, or a batch system's through dask-jobqueue.
    kind: Literal["local", "slurm", "pbs", "sge", "lsf", "htcondor"] = "local"
    # Batch jobs to submit (each starts options.processes workers); local: worker processes.
    jobs: int = Field(1, ge=1, le=10_000)
    # Keyword arguments of the cluster class (dask-jobqueue's docs list them per batch system).
    options: dict[str, Any] = Field(default_factory=dict)


def load_cluster_spec(path, study_path=None) -> dict:
    """A cluster spec file, validated, as plain data (what the study's manifest records)."""
    from ..config import load_yaml

    data, lines = load_yaml(path)
    return parse_cluster_spec(data, str(path), lines)


def parse_cluster_spec(data: dict, source: str = "<cluster>", lines: dict | None = None) -> dict:
    try:
        return ClusterSpec.model_validate(data, strict=True).model_dump(mode="json")
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            loc = tuple(str(p) for p in err["loc"])
            line = (lines or {}).get(loc[:1])
            where = f"{source}:{line}" if line else source
            problems.append(f"{where}: {'.'.join(loc) or '(top level)'}: "
                            f"{err['msg'].removeprefix('Value error, ')}")
        raise UserError(problems) from None


def build_cluster(spec: dict):
    """The cluster object a spec describes, not yet scaled (no job submitted, no worker)."""
    spec = ClusterSpec.model_validate(spec)
    if spec.kind == "local":
        from distributed import LocalCluster

        opts = {"threads_per_worker": 1, "processes": True, "host": "127.0.0.1",
                "dashboard_address": None, **spec.options}
        return LocalCluster(n_workers=0, **opts)
    try:
        import dask_jobqueue
    except ImportError:
        raise UserError(f"a {spec.kind} cluster needs dask-jobqueue: "
                        f"pip install 'sphlab[dask]'") from None
    # One thread per worker: a run is single-threaded numba code, and two in one process
    # would share (and fight over) its numba thread pool.
    opts = {"processes": 1, "cores": 1, **spec.options}
    try:
        return getattr(dask_jobqueue, JOBQUEUE[spec.kind])(**opts)
    except (TypeError, ValueError) as exc:  # an option the class does not take
        first = (str(exc).splitlines() or [""])[0].split(". ")[0]
        raise UserError(f"cluster spec: options for {spec.kind}: {first[:200]}") from None


def start_cluster(spec: dict):
    """Build the cluster and ask for its workers (a batch system: submit the jobs)."""
    parsed = ClusterSpec.model_validate(spec)
    cluster = build_cluster(spec)
    if parsed.kind == "local":
        cluster.scale(parsed.jobs)
    else:  # jobs, not workers: a job may start several (options.processes)
        cluster.scale(jobs=parsed.jobs)
    return cluster


def job_script(spec: dict) -> str:
    """The batch script one job of this spec would submit (for a check before submitting)."""
    cluster = build_cluster(spec)
    try:
        return cluster.job_script()
    finally:
        cluster.close()

