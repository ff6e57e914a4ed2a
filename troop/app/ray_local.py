"""A sweep's local Ray (`hydra/launcher=ray` without an address): troop starts it, passes a
signal on to its jobs and shuts it down.

Left to the Ray launcher, a local Ray takes over the sweep's SIGTERM: ray.init installs a
handler of its own (sys.exit) and Ray's C++ core a failure-signal handler that prints a stack
trace; the sweep then dies of SIGABRT and its workers' run.mcap are cut short. So troop starts
the local Ray itself, from the launcher's own init config, before the launcher would (it finds
Ray initialised and uses it), and installs its own handlers after it (troop.app.signals). On a
signal the sweep passes it on to the processes that run its jobs (each job's lock names its
process: troop.app.sweep.running_jobs) and waits until they have finished their files; a worker
whose job was interrupted then waits to be shut down, so that Ray neither retries its job nor
starts another on it. The sweep shuts the local Ray down before it aggregates, however it ends.
A Ray cluster (an address given) is left as it was: the launcher connects to it.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress

from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from troop.app import signals

RAY_LOCAL_ONLY = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"  # "0": a local Ray binds 127.0.0.1 only
OBJECT_STORE_BYTES = 78643200  # the Ray launcher's default object_store_memory (its _core.py)
POLL_SECONDS = 0.05

STARTED: list[Callable[[int, float], None]] = []  # the local Ray troop started: its pass-on


def local_ray(config: DictConfig) -> DictConfig | None:
    """The Ray launcher's init config when it would start a local Ray (no address given, in
    hydra.launcher.ray.init.address or RAY_ADDRESS), else None."""
    target = str(OmegaConf.select(config, "hydra.launcher._target_", default=""))
    init = OmegaConf.select(config, "hydra.launcher.ray.init", default=None)
    if not target.endswith(".RayLauncher") or not isinstance(init, DictConfig):
        return None
    if init.get("address") not in (None, "local") or os.environ.get("RAY_ADDRESS"):
        return None  # the user asked for a cluster
    return init


def start(config: DictConfig, running_jobs: Callable[[], set[int]]) -> None:
    """Start the sweep's local Ray, if it has one, on 127.0.0.1 only.

    troop asks for a new one ("local", not a cluster found on this machine) and sets
    RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 (unless set), with which Ray takes 127.0.0.1 as the
    node's address and binds its servers (GCS, raylet, workers, agents, dashboard) to it. Its
    workers inherit WAITS_FOR_SHUTDOWN; a signal is passed on to `running_jobs` (their pids).
    A signal while Ray starts (some 10 s) is held until ray.init has returned.
    """
    init = local_ray(config)
    if init is None:
        return
    with read_write(init), open_dict(init):
        init.address = "local"
        init.setdefault("object_store_memory", OBJECT_STORE_BYTES)  # as the launcher would
    arguments = OmegaConf.to_container(init, resolve=True)
    assert isinstance(arguments, dict)
    os.environ.setdefault(RAY_LOCAL_ONLY, "0")
    import ray

    def pass_on(signum: int, deadline: float) -> None:
        pass_to_jobs(running_jobs, signum, deadline)

    os.environ[signals.WAITS_FOR_SHUTDOWN] = "1"  # the raylet's environment, and its workers'
    try:
        with signals.interrupts_held(), sigterm_left_to_troop():  # until Ray has started
            ray.init(**{str(k): v for k, v in arguments.items()})
            STARTED.append(pass_on)
            signals.OTHER_WORKERS.append(pass_on)
    finally:
        del os.environ[signals.WAITS_FOR_SHUTDOWN]


@contextmanager
def sigterm_left_to_troop() -> Iterator[None]:
    """Keep ray.init from installing its own SIGTERM handler (sys.exit(15) wherever ray.init
    has got to: a local Ray cut short leaves its agents running), so that troop's holds a
    SIGTERM until the local Ray has started."""
    import ray._private.utils as ray_utils

    installer = getattr(ray_utils, "set_sigterm_handler", None)
    if installer is None:  # (another Ray: as it comes)
        yield
        return
    ray_utils.set_sigterm_handler = lambda handler: None
    try:
        yield
    finally:
        ray_utils.set_sigterm_handler = installer


def pass_to_jobs(running_jobs: Callable[[], set[int]], signum: int, deadline: float) -> None:
    """Send `signum` to every process that runs a job (also to one that starts a job meanwhile)
    until none runs one, or until `deadline`."""
    sent = {os.getpid()}
    while (jobs := running_jobs()) and time.monotonic() < deadline:
        for pid in jobs - sent:
            with suppress(ProcessLookupError):
                os.kill(pid, signum)
        sent |= jobs
        time.sleep(POLL_SECONDS)


def shutdown() -> None:
    """Shut down the local Ray troop started (if any), waiting until its processes have ended:
    its workers go with its raylet."""
    if not STARTED:
        return
    signals.OTHER_WORKERS.remove(STARTED.pop())
    import ray

    ray.shutdown(wait_for_processes=True)
