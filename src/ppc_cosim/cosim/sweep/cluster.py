"""The Dask cluster of a sweep: a LocalCluster on this machine's cores, or an existing one by address.

A LocalCluster has worker processes with one thread each: a pythonfmu FMU
runs Python inside the worker, so threads would serialise on the GIL and
share ``sys.modules``. A remote worker needs the package installed and the
FMU files at the same paths as the client, which :func:`check_workers`
checks before anything is submitted.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from ...errors import PpcCosimError
from ..scenario import SweepRun

__all__ = ["DEFAULT_RETRIES", "check_workers", "dask_client", "default_workers", "worker_preload"]

DEFAULT_RETRIES = 2
"""Dask retries of a task that raised, and reschedules of a task whose worker died."""


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def dask_client(
    scheduler: str | None = None, workers: int | None = None, retries: int = DEFAULT_RETRIES
) -> Iterator[Any]:
    """A dask.distributed Client: of the cluster at ``scheduler``, else of a new LocalCluster.

    The LocalCluster has ``workers`` worker processes (default: the cores),
    one thread each, listens on 127.0.0.1 only (its HTTP server on a free port),
    reschedules a task whose worker died up to ``retries`` times, and its
    workers import this copy of ppc_cosim (:func:`worker_preload`).
    """
    import logging

    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise PpcCosimError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    if workers is not None and workers < 1:
        raise PpcCosimError(f"--workers {workers}: expected at least 1 worker")
    with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
        cluster = LocalCluster(
            n_workers=workers or default_workers(),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",  # the HTTP server (health, metrics) on a free port
            silence_logs=logging.ERROR,
            preload=[worker_preload()],
        )
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def worker_preload() -> str:
    """The text of a Dask worker preload script: drop from sys.path every folder holding a ppc_cosim
    other than this one.

    A LocalCluster worker starts with the client's sys.path, and pythonfmu puts
    there, ahead of the package, the resources folder of every FMU the client
    instantiated; each holds a partial ppc_cosim (models, fmi), through which
    ``ppc_cosim.cosim`` would be imported from whatever copy an installation
    points at, not this one.
    """
    root = str(Path(__file__).resolve().parents[3])  # the folder this ppc_cosim package is in
    return (
        "import os, sys  # ppc-cosim: import the client's ppc_cosim\n"
        "sys.path[:] = [p for p in sys.path if not os.path.isdir(os.path.join(p or os.curdir, 'ppc_cosim'))"
        f" or os.path.realpath(p or os.curdir) == {root!r}]\n"
    )


def _missing_files(paths: Sequence[str]) -> list[str]:
    """On a worker: the files among ``paths`` it cannot see."""
    return [p for p in paths if not os.path.isfile(p)]


def check_workers(client: Any, runs: Sequence[SweepRun]) -> int:
    """Check that the cluster has workers that import ppc_cosim and see every FMU; return their count."""
    fmus = sorted({str(inst.fmu) for run in runs for inst in run.plan.instances})
    try:
        answers = client.run(_missing_files, fmus)
    except Exception as exc:
        raise PpcCosimError(
            f"the Dask workers cannot run ppc_cosim ({type(exc).__name__}: {exc}); "
            "expected the package installed on every worker"
        ) from None
    if not answers:
        raise PpcCosimError("the Dask cluster has no workers")
    for worker, missing in sorted(answers.items()):
        if missing:
            raise PpcCosimError(
                f"Dask worker {worker} cannot see {missing[0]}"
                + (f" and {len(missing) - 1} more FMU file(s)" if len(missing) > 1 else "")
                + "; expected every FMU at the same path on every worker (a shared filesystem)"
            )
    return len(answers)
