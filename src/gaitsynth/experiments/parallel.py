"""Run independent tasks (one per seed, grid point or learner run) serially, on a local
process pool, or on Dask (a LocalCluster started here, or the cluster at a scheduler's
address); each result goes to ``finish`` in the calling process as it arrives, so that
the caller writes it (atomically) at once and a rerun can skip it."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from gaitsynth.errors import ConfigError

EXECUTORS = ("serial", "processes", "local-cluster", "dask")


def executor_of(workers: int, local_cluster: int | None, scheduler: str | None) -> tuple[str, int]:
    """The CLI's --workers / --local-cluster / --scheduler as (executor, workers)."""
    if scheduler and local_cluster:
        raise ConfigError("give --scheduler or --local-cluster, not both")
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if local_cluster is not None:
        if local_cluster < 1:
            raise ConfigError(f"--local-cluster must be >= 1, got {local_cluster}")
        return "local-cluster", local_cluster
    if scheduler:
        return "dask", workers
    return ("serial" if workers == 1 else "processes"), workers


def run_tasks(
    fn: Callable[..., Any],
    tasks: Sequence[tuple[Any, ...]],
    finish: Callable[[tuple[Any, ...], Any], None],
    *,
    executor: str = "serial",
    workers: int = 2,
    scheduler: str | None = None,
) -> None:
    """Call ``fn(*task)`` for every task and ``finish(task, result)`` for each result in
    the order they complete. ``fn`` must be a module-level function (it is pickled)."""
    if executor not in EXECUTORS:
        raise ConfigError(f"unknown executor {executor!r} (expected {', '.join(EXECUTORS)})")
    if not tasks:
        return
    if executor == "serial":
        for t in tasks:
            finish(t, fn(*t))
    elif executor == "processes":
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = {pool.submit(fn, *t): t for t in tasks}
            for f in as_completed(futs):
                finish(futs[f], f.result())
    else:
        try:
            from dask.distributed import Client, LocalCluster
            from dask.distributed import as_completed as dask_completed
        except ImportError:
            raise ConfigError("Dask is not installed: pip install 'gaitsynth[scale]'") from None
        cluster = None
        if executor == "local-cluster":
            cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as e:
                msg = f"cannot reach the Dask scheduler at {scheduler!r}: {e}"
                raise ConfigError(msg) from None
        try:
            futs = {client.submit(fn, *t, pure=False): t for t in tasks}
            for f in dask_completed(list(futs)):
                finish(futs[f], f.result())
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
