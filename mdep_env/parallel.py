"""The Ray bootstrap both sweeps share: start or attach to Ray, on loopback when embedded; the node running a task.

``mdep sweep`` (:mod:`mdep_env.sweep`, Ray tasks of launches) and ``python -m agents.sweep`` (Ray Tune
trials) start Ray the same way: :func:`prepare_embedded` before Ray is imported, then :func:`start_ray`.
Nothing here knows what the tasks run. Ray is imported only inside these functions: ``import
mdep_env.parallel`` costs nothing where Ray is not used (or not installed).
"""

from __future__ import annotations

import os
import platform
import sys

__all__ = ["RayUnavailableError", "node_id", "prepare_embedded", "ray_node_addresses", "start_ray"]


class RayUnavailableError(ValueError):
    """Ray is not installed (the command then exits 2 with this one line)."""


def prepare_embedded(address: str | None) -> None:
    """Without ``address``: set ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` (unless the user set it). Call before importing Ray.

    On Linux, Ray 2.61 otherwise registers the machine's external interface address even for an embedded
    instance; an embedded sweep needs no network (machines that allow loopback traffic only cannot run it
    otherwise). Ray reads the variable when it is imported, so this must run first. With ``address`` the
    cluster's own settings are left alone.
    """
    if address is None:
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")


def start_ray(address: str | None = None, num_cpus: int | None = None) -> bool:
    """Connect to Ray; return True when this call started it (the caller then shuts it down).

    Without ``address`` Ray starts embedded with ``num_cpus`` CPUs (default: all) and no dashboard, on
    loopback (:func:`prepare_embedded`; a warning names the address if Ray was imported too early to bind
    there). With ``address`` (``auto``, ``HOST:PORT`` or ``ray://HOST:PORT``) it attaches to that cluster.
    A process already connected keeps its connection.
    """
    prepare_embedded(address)
    try:
        import ray
    except ImportError:
        raise RayUnavailableError("Ray is not installed: pip install 'mdep-env[ray]' (or use --serial)") from None
    if ray.is_initialized():
        return False
    if address is None:
        # "local": always a new instance, never an attach to another Ray running on the machine (which refuses num_cpus)
        ray.init(address="local", num_cpus=num_cpus or os.cpu_count(), include_dashboard=False, log_to_driver=False)
        ip = ray.util.get_node_ip_address()
        if ip != "127.0.0.1":
            print(f"warning: the embedded Ray instance registered {ip}, not 127.0.0.1: Ray was imported before "
                  "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 was set (set it in the environment)", file=sys.stderr)
    else:
        ray.init(address=address, log_to_driver=False)
    return True


def ray_node_addresses() -> list[str]:
    """The addresses of the connected Ray cluster's live nodes."""
    import ray

    return sorted({n["NodeManagerAddress"] for n in ray.nodes() if n["Alive"]})


def node_id() -> str:
    """The Ray node running this launch, or the host name outside Ray (Ray is not imported for that)."""
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        return ray.get_runtime_context().get_node_id()
    return platform.node()
