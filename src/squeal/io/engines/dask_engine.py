"""Engine ``dask``: the one-site reader's per-file aggregation as tasks on a
``dask.distributed`` cluster (an address, or a local cluster of worker processes)."""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence

from squeal.errors import SquealError
from squeal.io import network as nw
from squeal.io import passes
from squeal.io.engines.aggregates import FileAggregate, require_package
from squeal.io.engines.reader import aggregate_one

#: Seconds to reach a Dask scheduler, and for it to have at least one worker.
CONNECT_TIMEOUT_S = 10


def aggregate_dask(files: Sequence[nw.PassesFile], zone_of, lenient: bool,
                    max_speed_kmh: float = passes.MAX_SPEED_KMH,
                    scheduler: str | None = None, workers: int = 2) -> list[FileAggregate]:
    """Every file through :func:`aggregate_file` as one task on a ``dask.distributed`` cluster:
    the one at ``scheduler`` (``tcp://HOST:PORT``), or a local cluster of ``workers``
    processes started and stopped here. Errors come back as values; the first in file order
    is raised."""
    distributed = require_package("distributed", "dask")
    # stderr is the run's one line: the cluster's own log (a task cancelled by Ctrl-C, an
    # event loop slow under load) stays out of it; errors come back as exceptions or values
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    Client, LocalCluster = distributed.Client, distributed.LocalCluster  # noqa: N806

    zones = {f.site: zone_of(f.site) for f in files if f.site is not None}
    if any(f.site is None for f in files):  # files with a site column: every zone listed
        zones = None

    def run(client) -> list[FileAggregate]:
        futures = client.map(aggregate_one, list(files),
                             zone_of=zone_of if zones is None else zones.get,
                             lenient=lenient, keep_error=True, max_speed_kmh=max_speed_kmh,
                             pure=False)
        try:
            out = [r for rs in client.gather(futures) for r in rs]
        except (distributed.KilledWorker, distributed.client.FutureCancelledError,
                OSError) as err:
            reason = " ".join(str(err).split()) or type(err).__name__
            raise SquealError(f"engine dask: the cluster lost the work: {reason}") from None
        for r in out:
            if r.error is not None:
                raise r.error
        return out

    if scheduler:
        try:
            _probe_scheduler(scheduler, CONNECT_TIMEOUT_S)
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except TimeoutError:
            raise SquealError(f"--scheduler {scheduler}: cannot reach the Dask scheduler: "
                              f"no answer within {CONNECT_TIMEOUT_S} s") from None
        except SquealError:
            raise
        except Exception as err:  # noqa: BLE001 (any address: tls:// without a context, ucx://)
            reason = " ".join(str(err).split()) or type(err).__name__
            raise SquealError(f"--scheduler {scheduler}: cannot reach the Dask scheduler: "
                              f"{reason}") from None
        with client:
            try:
                client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
            except TimeoutError:
                raise SquealError(f"--scheduler {scheduler}: the Dask scheduler has no worker "
                                  f"(none joined within {CONNECT_TIMEOUT_S} s)") from None
            return run(client)
    with LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                      dashboard_address=":0", host="127.0.0.1",
                      silence_logs=logging.CRITICAL) as cluster, \
            Client(cluster) as client:
        return run(client)


def _probe_scheduler(address: str, timeout_s: float) -> None:
    """Ask ``address`` who it is, all within ``timeout_s`` (a ``Client`` waits forever for
    a listener that accepts and never answers); anything but a Dask scheduler is an error."""
    import asyncio

    from distributed.comm import connect

    async def identity():
        comm = await connect(address, timeout=timeout_s)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    reply = asyncio.run(asyncio.wait_for(identity(), timeout_s))
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise SquealError(f"--scheduler {address}: not a Dask scheduler (it answered as "
                          f"{reply.get('type') if isinstance(reply, dict) else type(reply)})")


def default_workers() -> int:
    """Local Dask workers when none is given: 2, or fewer on a one-core machine."""
    return max(1, min(2, os.cpu_count() or 1))
