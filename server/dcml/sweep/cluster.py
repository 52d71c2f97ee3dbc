"""Where a sweep's tasks run: a local cluster of isolated worker processes on this machine, or an
existing Dask scheduler given by address.

The local cluster is Dask's `SpecCluster`, the base of `LocalCluster`: the scheduler in this process,
each worker a process of its own (a Nanny, which restarts a worker that died, and its Worker). The
workers are started as every child of dcml is (`dcml.isolation`): `python -I` (neither the
current folder nor a script's folder on `sys.path`, no `PYTHON*` variables) in a private empty folder,
given this process's `sys.path` less what a workspace controls, so a `numpy.py` in the folder a sweep
is started from never runs in a worker. A worker ends when this process does, killed or not (it
watches its parent), so a killed `dcml sweep` leaves no worker behind.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import signal
import tempfile
from typing import Any

from .. import isolation

#: The worker's program after `isolation.bootstrap` (its `sys.path` from the first argument): a watch
#: on its parent, then Dask's own `dask spec` command with the remaining arguments.
WORKER = """\
import os, threading, time
def watch(parent=os.getppid()):
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(0)
threading.Thread(target=watch, daemon=True).start()
sys.argv = ["dask-spec", *sys.argv[2:]]
from distributed.cli.dask_spec import main
main()
"""
BOOT = isolation.bootstrap(WORKER)


def available_processors() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def worker_class() -> type:
    """The `ProcessInterface` of one isolated worker (Dask imported when a cluster is made)."""
    from distributed.deploy.spec import ProcessInterface

    class IsolatedWorker(ProcessInterface):
        def __init__(self, scheduler: str, name: Any = None, folder: str = "", log: str = "") -> None:
            self.scheduler, self.folder, self.log = scheduler, folder, log
            self.process: asyncio.subprocess.Process | None = None
            super().__init__(scheduler, name)
            self.name = name

        async def start(self) -> None:
            spec = {
                "cls": "distributed.Nanny",
                "opts": {
                    "name": self.name,
                    "nthreads": 1,  # the runs are CPU-bound Python: one at a time per process
                    "host": "127.0.0.1",
                    "local_directory": self.folder,
                    "silence_logs": 40,  # errors only
                    "death_timeout": 60,
                },
            }
            hello = json.dumps(isolation.hello())
            with open(self.log, "ab") as log:
                self.process = await asyncio.create_subprocess_exec(
                    *isolation.python(BOOT, hello, self.scheduler, "--spec", json.dumps(spec)),
                    cwd=self.folder,
                    stdin=asyncio.subprocess.DEVNULL,
                    stdout=log,
                    stderr=log,
                    start_new_session=True,
                )
            await super().start()

        async def close(self) -> None:
            if self.process is not None and self.process.returncode is None:
                with contextlib.suppress(OSError):  # the Nanny and its Worker: one process group
                    os.killpg(self.process.pid, signal.SIGKILL)
                await self.process.wait()
            self.process = None
            await super().close()

    return IsolatedWorker


def local_cluster(workers: int) -> Any:
    """A SpecCluster of `workers` isolated worker processes, its scheduler in this process on 127.0.0.1."""
    import logging

    import dask
    from distributed import Scheduler, SpecCluster

    folder = tempfile.mkdtemp(prefix="dcml-sweep-")
    cls = worker_class()
    spec = {
        i: {"cls": cls, "options": {"folder": folder, "log": os.path.join(folder, f"worker-{i}.log")}}
        for i in range(workers)
    }
    scheduler = {"cls": Scheduler, "options": {"host": "127.0.0.1", "port": 0, "dashboard_address": "127.0.0.1:0"}}
    # every task sent to a worker at once (none waits at the scheduler for a worker to ask): a worker
    # that dies still gives its tasks back, and idle workers steal from busy ones
    with dask.config.set({"distributed.scheduler.worker-saturation": float("inf")}):
        return SpecCluster(workers=spec, scheduler=scheduler, silence_logs=logging.ERROR, name="dcml-sweep")
