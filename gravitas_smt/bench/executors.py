"""Where independent, seeded jobs run: serially, on a local Dask cluster, or on a remote one.

Each job is a pure function of its arguments (a simulation of one seed, one
benchmark cell), so its result does not depend on the executor: the serial
executor is the reference and a test compares a real loopback Dask cluster
against it. Results come back in submission order.

>>> run_all(pow, [(2, 3), (3, 2)], scheduler="serial")
[8, 9]
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from contextlib import contextmanager
from typing import Any

from ..errors import OptionError

#: the executors ``--scheduler`` accepts besides a Dask scheduler address
LOCAL_SCHEDULERS = ("serial", "local")


@contextmanager
def dask_client(scheduler: str, workers: int = 2):
    """A ``dask.distributed.Client``: a new local process cluster (``"local"``) or one at an address.

    The local cluster listens on loopback only, with one thread per worker
    process (the jobs hold the GIL), and is closed on exit.
    """
    import logging

    from dask.distributed import Client, LocalCluster

    if scheduler == "local":
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,  # not the nanny's shutdown chatter on the user's terminal
        )
        try:
            with Client(cluster) as client:
                yield client
        finally:
            cluster.close()
    else:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise OptionError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        with client:
            yield client


def run_all(
    func: Callable[..., Any],
    arglists: Iterable[Sequence[Any]],
    scheduler: str = "local",
    workers: int = 2,
    progress: Callable[[int], None] | None = None,
) -> list[Any]:
    """``[func(*args) for args in arglists]``, computed on the chosen executor.

    ``scheduler`` is ``"serial"`` (this process), ``"local"`` (a fresh local
    Dask process cluster of ``workers`` workers) or the address of a running
    Dask scheduler (``tcp://host:port``). ``progress(n)`` is called once per
    finished job with the number finished so far.
    """
    jobs = [tuple(a) for a in arglists]
    if scheduler == "serial":
        out = []
        for args in jobs:
            out.append(func(*args))
            if progress:
                progress(len(out))
        return out
    from dask.distributed import as_completed

    with dask_client(scheduler, workers) as client:
        futures = [client.submit(func, *args, pure=False) for args in jobs]
        index = {f.key: i for i, f in enumerate(futures)}
        results: list[Any] = [None] * len(futures)
        for done, fut in enumerate(as_completed(futures), start=1):
            results[index[fut.key]] = fut.result()
            if progress:
                progress(done)
        return results
