"""A Dask scheduler's address: its form, checked at once, before anything is read or flown (issue 24).

:func:`check_scheduler_address` needs nothing beyond the standard library; :func:`probe_scheduler`, that a
scheduler answers there, is :mod:`entryguide.campaign.dask_probe`'s: it needs the dask extra, and it loads
when an address is probed (with asyncio, a measured start-up cost: see that module's docstring).
"""
from __future__ import annotations

import re

from entryguide.errors import ConfigError

SCHEDULER_SCHEMES = ("tcp", "tls")  # a bare HOST:PORT is tcp://HOST:PORT, as for distributed

_ADDRESS = re.compile(r"(?:(?P<scheme>[^:/]*)://)?(?P<host>\[[0-9A-Fa-f:.%]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]+)")
_HOSTNAME = re.compile(r"(?!-)[A-Za-z0-9_-]{1,63}(?<!-)(?:\.(?!-)[A-Za-z0-9_-]{1,63}(?<!-))*\.?")


def check_scheduler_address(address) -> str:
    """``address`` stripped if it has the form SCHEME://HOST:PORT (SCHEME tcp or tls, default tcp; HOST a name,
    an IPv4 address or an [IPv6] one; PORT in 1 to 65535); ConfigError on --scheduler otherwise, at once."""
    shape = (f"must be a Dask scheduler address tcp://HOST:PORT (or tls://HOST:PORT) with PORT in 1 to 65535, "
             f"got {address!r}")
    if not isinstance(address, str):
        raise ConfigError("‹scheduler›", shape)
    address = address.strip()
    m = _ADDRESS.fullmatch(address)
    if m is None:
        raise ConfigError("‹scheduler›", shape)
    scheme, host, port = (m["scheme"] if m["scheme"] is not None else "tcp").lower(), m["host"], int(m["port"])
    if scheme not in SCHEDULER_SCHEMES:
        raise ConfigError("‹scheduler›", f"the scheme must be one of {', '.join(s + '://' for s in SCHEDULER_SCHEMES)}"
                          f", got {address!r}")
    if not 1 <= port <= 65535:
        raise ConfigError("‹scheduler›", f"the port must be in 1 to 65535, got {port} in {address!r}")
    if not host.startswith("[") and not _HOSTNAME.fullmatch(host):
        raise ConfigError("‹scheduler›", f"{host!r} is not a host name or IP address, in {address!r}")
    return address


def _split_address(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of a checked address; the host of an IPv6 address without its brackets."""
    m = _ADDRESS.fullmatch(address)
    return (m["scheme"] or "tcp").lower(), m["host"].strip("[]"), int(m["port"])


def probe_scheduler(address: str, timeout: float) -> None:
    """Return once a Dask scheduler answers at ``address`` (checked) within ``timeout`` s; CampaignError else
    (:func:`entryguide.campaign.dask_probe.probe_scheduler`)."""
    # lazy: the dask extra (optional: distributed, msgpack, tornado) and asyncio (26-39 ms, dask_probe's docstring)
    from entryguide.campaign.dask_probe import probe_scheduler as probe

    probe(address, timeout)
