"""The sweep's engine: Dask (distributed). The samples go in chunks, one
task each (svsdp.sweep.sample.run_chunk), to a LocalCluster of worker
processes on this machine, or to an existing cluster by its scheduler's
address; the rows come back in sample order, whatever order they finished
in. The workers need the same svsdp installation and the scenario file at
the same path as the client (a shared checkout).

The local cluster's workers are spawned processes (Dask's default): a
script that calls run() must guard its top level with `if __name__ ==
"__main__":`; the `svsdp` command does."""
from __future__ import annotations

import contextlib
import logging
import math
import os
import pathlib
import time
from typing import Iterator

from .sample import Sample, Setup, run_chunk

CHUNK_SIZE = 10   # samples per task at most: a fig9 sample runs 0.1-0.5 s, a task costs the scheduler about 1 ms
CONNECT_TIMEOUT_S = 30   # to an existing scheduler
TASKS_PER_WORKER = 4   # at least, when there are enough samples: no worker left idle at the end


def chunk_length(n_samples: int, n_workers: int, chunk_size: int = CHUNK_SIZE) -> int:
    """Samples per task: chunk_size, smaller for a small sweep so that each
    worker gets TASKS_PER_WORKER tasks."""
    return max(1, min(chunk_size, math.ceil(n_samples / (TASKS_PER_WORKER * max(1, n_workers)))))


@contextlib.contextmanager
def client(scheduler: str | None = None, workers: int | None = None) -> Iterator["distributed.Client"]:  # noqa: F821
    """A Dask client: to the scheduler at `scheduler` (an address such as
    tcp://10.0.0.5:8786, or a scheduler file written by `dask scheduler
    --scheduler-file`), else to a new LocalCluster of `workers` processes
    (default os.cpu_count()), one thread each, closed afterwards."""
    from distributed import Client, LocalCluster

    from ..config import ConfigError

    if scheduler:
        if workers:
            raise ConfigError("--workers", str(workers), "sets the local cluster's size; an existing cluster "
                                                         "(--scheduler) has the workers it has")
        path = pathlib.Path(scheduler)
        try:
            c = Client(scheduler_file=str(path), timeout=CONNECT_TIMEOUT_S) if path.is_file() else \
                Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError("--scheduler", scheduler, f"no Dask scheduler there ({exc})") from None
        with c:
            yield c
        return
    # on the loopback interface (LocalCluster's default host); no dashboard,
    # and the scheduler's HTTP endpoints (health, metrics) on a free port
    with LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                      dashboard_address=None, scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as c:
        yield c


def run(setup: Setup, samples: list[Sample], scheduler: str | None = None, workers: int | None = None,
        chunk_size: int = CHUNK_SIZE, progress: bool = True) -> tuple[list[dict], dict]:
    """Run every sample on the cluster, in tasks of chunk_length samples;
    (rows in sample order, timing {start_s: the cluster up and the client
    connected, run_s: first submit to last row, workers: the cluster's
    worker count, chunk: samples per task})."""
    from distributed import as_completed

    from ..progress import progress as progress_bar

    t0 = time.perf_counter()
    with client(scheduler, workers) as c:
        t1 = time.perf_counter()
        n_workers = len(c.scheduler_info(n_workers=-1)["workers"]) if scheduler else (workers or os.cpu_count() or 1)
        step = chunk_length(len(samples), n_workers, chunk_size)
        chunks = [samples[i:i + step] for i in range(0, len(samples), step)]
        futures = [c.submit(run_chunk, setup, chunk, pure=False) for chunk in chunks]
        rows: list[dict] = []
        with progress_bar(len(samples), "sweep", quiet=not progress, unit="sample") as bar:
            for future in as_completed(futures):
                done = future.result()
                rows.extend(done)
                bar.update(len(done))
        t2 = time.perf_counter()
    rows.sort(key=lambda r: r["index"])
    return rows, {"start_s": t1 - t0, "run_s": t2 - t1, "workers": n_workers, "chunk": step}
