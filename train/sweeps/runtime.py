"""Starting (or joining) Ray for a sweep.

Local by default: ``ray.init`` starts a private Ray on this machine with ``num_cpus`` CPUs (all
of them unless told). ``address`` joins an existing cluster instead (``auto``, or
``ray://host:10001`` / ``host:6379``); its nodes must have this project installed in the same
Python environment, since only environment variables are shipped (never the source tree: Ray
would upload the whole working directory, runs and videos included).

If Ray is already initialised in this process (a test fixture, a notebook), the session is
reused and left running.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
from collections.abc import Iterator
from pathlib import Path

#: The repository root (parent of the ``train`` package), put on the workers' PYTHONPATH so they
#: import this checkout even when the driver runs from another directory.
REPO_ROOT = Path(__file__).resolve().parents[2]


def _quiet_env() -> None:
    # Ray asks about usage statistics on first use; a sweep must never stop to ask.
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    # Tune's new console output prints an experiment banner even at verbose=0; the legacy
    # reporter is silent at verbose=0 (the sweep prints its own one-line progress).
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")


def worker_env() -> dict[str, str]:
    """Environment variables of the Ray workers (the project on ``PYTHONPATH``, quiet Ray)."""
    path = [str(REPO_ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    return {
        "PYTHONPATH": os.pathsep.join(dict.fromkeys(path)),
        "RAY_USAGE_STATS_ENABLED": "0",
    }


#: The pip extra that installs Ray Tune and Optuna (pyproject.toml).
INSTALL_HINT = "pip install -e '.[sweep]'"


def require_ray(optuna: bool = False) -> None:
    """ValueError (one line, with the install command) unless Ray Tune -- and Optuna when
    ``optuna`` -- can be imported; called before a sweep writes anything."""
    try:
        import ray  # noqa: F401
        import ray.tune  # noqa: F401
    except ImportError:
        raise ValueError(f"train.sweep needs Ray: {INSTALL_HINT}") from None
    if optuna:
        try:
            import optuna as _optuna  # noqa: F401
        except ImportError:
            raise ValueError(f"train.sweep --search optuna needs Optuna: {INSTALL_HINT}") from None


def check_reachable(address: str, timeout: float = 5.0) -> None:
    """Refuse a ``host:port`` (or ``ray://host:port``) cluster address where nothing answers.

    Ray itself retries such an address every few seconds without end (and ignores SIGTERM while
    it does), so the sweep would hang instead of reporting it. ``auto`` and addresses without a
    port are left to Ray.

    Raises:
        ValueError: if no connection to ``host:port`` opens within ``timeout`` seconds.
    """
    host, sep, port = address.split("://", 1)[-1].rpartition(":")
    if not sep or not host or not port.isdigit():
        return
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as e:
        raise ValueError(f"cannot start or join the Ray cluster at {address}: nothing answers at "
                         f"{host}:{port} ({e})") from None


def init_ray(address: str | None = None, num_cpus: int | None = None) -> bool:
    """Initialise Ray unless it already is. Returns True if this call started the session.

    Args:
        address: ``None`` for a local Ray on this machine, else the address of a cluster.
        num_cpus: CPUs of the local Ray (default ``os.cpu_count()``); ignored with ``address``.

    Raises:
        ValueError: if ``num_cpus`` is not a positive integer, or Ray cannot start / connect.
    """
    _quiet_env()
    import ray

    if ray.is_initialized():
        return False
    if num_cpus is not None and (isinstance(num_cpus, bool) or not isinstance(num_cpus, int) or num_cpus < 1):
        raise ValueError(f"invalid num_cpus={num_cpus!r}: must be an integer >= 1")
    kwargs = {
        "logging_level": logging.WARNING,  # no "Started a local Ray instance" banner on stderr
        "include_dashboard": False,
        "log_to_driver": False,
        "ignore_reinit_error": True,
        "runtime_env": {"env_vars": worker_env()},
    }
    if address:
        check_reachable(address)
        kwargs["address"] = address
    else:
        kwargs["num_cpus"] = num_cpus or os.cpu_count() or 1
    try:
        ray.init(**kwargs)
    except (ConnectionError, RuntimeError, ValueError) as e:
        where = f"the Ray cluster at {address}" if address else "a local Ray"
        first = str(e).splitlines()[0] if str(e) else repr(e)
        raise ValueError(f"cannot start or join {where}: {first}") from None
    return True


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[None]:
    """``init_ray`` for the duration of a ``with`` block; shuts down only a session it started."""
    started = init_ray(address, num_cpus)
    try:
        yield
    finally:
        if started:
            import ray

            ray.shutdown()
