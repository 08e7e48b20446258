"""The probe that a Dask scheduler answers at an address (issue 24).

The probe runs before distributed's Client meets the address: a server there that is not a Dask
scheduler (silent, HTTP, garbage, a huge frame length, TLS on one side only, a closed port) is one
line within the deadline, with nothing huge allocated and nothing of the server's executed.  It
speaks through distributed's own connection code where that code holds these guarantees and by
hand where it does not.  What distributed 2026.11 bounds and what it does not:

* ``distributed.comm.core.connect(addr, timeout)`` bounds only its connection attempts (a refused
  one is retried until the timeout runs out); the handshake after them, ``await comm.read()``,
  has no time-out: a server that accepts and says nothing holds it for ever.
* ``distributed.comm.tcp.TCP.read`` allocates the frame length the peer sends before reading the
  frame (``read_bytes_rw`` -> ``host_array(n)``): the 8 bytes ``HTTP/1.1`` ask for 3 EiB
  (MemoryError), a forged length of 16 GiB is allocated and waited for.  No setting bounds it:
  ``distributed.comm.shard`` splits the frames it writes, ``distributed.comm.offload`` moves large
  decodes to a thread, ``distributed.comm.timeouts.tcp`` is a TCP keep-alive (a live silent peer
  answers it); ``timeouts.connect`` is connect()'s default timeout.
* ``distributed.protocol.core.loads`` unpickles a ``__Pickled__`` sub-frame even with
  ``deserialize=False``, and logs a traceback at CRITICAL for bytes that are not msgpack.

So: the name is resolved on a daemon thread (``getaddrinfo`` has no time-out, and asyncio's
executor threads are joined at interpreter exit); distributed's connector opens the connection
(TCP, or TLS with Dask's TLS configuration), once per address, under the deadline; the server's
first frame, its handshake, is read here, its length at most MAX_HANDSHAKE_BYTES, and decoded as
plain msgpack; only a server that sent a Dask handshake is answered by distributed's comm (our
handshake, an ``identity`` request and its reply).  Past its handshake a server is trusted as
distributed trusts a scheduler: the Client that follows reads and unpickles whatever it sends, so
bounding the reply here would protect nothing.

This module needs the dask extra and imports it, and asyncio, at its top: it is loaded only when an
address is probed (:func:`entryguide.campaign.dask_scheduler.probe_scheduler`), never by a command
that flies no Dask campaign; asyncio alone is a measured start-up cost (26-39 ms on top of entryguide's
own imports, `python -X importtime -c "import entryguide.cli, entryguide.campaign.run; import asyncio"`,
2-core shared machine).  The address's form is checked in :mod:`entryguide.campaign.dask_scheduler`.
"""
from __future__ import annotations

import asyncio
import socket
import ssl
import struct
import threading
import time

import msgpack
from distributed.comm.addressing import unparse_host_port
from distributed.comm.core import CommClosedError
from distributed.comm.registry import get_backend
from distributed.protocol.utils import unpack_frames
from distributed.security import Security
from tornado.iostream import StreamClosedError

from entryguide.campaign.dask_scheduler import _split_address
from entryguide.errors import CampaignError

MAX_HANDSHAKE_BYTES = 1 << 16  # a Dask handshake is about 60 bytes; a larger first frame is someone else
PEEK_S = 0.2  # after a first frame that is not Dask's: how long to wait for more of it, to show it


class _NoScheduler(Exception):
    """Inside probe_scheduler: what was found instead of a Dask scheduler; ``{address}`` and ``{timeout}`` in
    its text are filled in."""


def probe_scheduler(address: str, timeout: float) -> None:
    """Return once a Dask scheduler answers at ``address`` (checked) within ``timeout`` s; CampaignError else.

    The error is one line on --scheduler: nothing listens there, nobody answers in time, or the
    server answers but is not a Dask scheduler (see the module docstring for how it is asked).
    """
    scheme, host, port = _split_address(address)
    deadline = time.monotonic() + timeout
    try:
        args = _connection_args(scheme)
        places = _resolve(host, port, deadline)
        reply = _on_a_loop_of_its_own(_ask_identity(scheme, places, port, args, deadline), deadline)
        if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
            kind = str(reply.get("type"))[:40] if isinstance(reply, dict) and reply.get("type") else None
            raise _NoScheduler("the server at {address} is " + (f"a Dask {kind}, not a scheduler" if kind else
                                                                 "not a Dask scheduler (no identity)"))
    except _NoScheduler as exc:
        message = str(exc).replace("{address}", address).replace("{timeout}", f"{timeout:g}")
        raise CampaignError(f"‹scheduler›: {message}") from None


def _connection_args(scheme: str) -> dict:
    """What distributed's Client would connect with (Dask's security configuration); tls:// needs its TLS part."""
    args = Security().get_connection_args("client")
    if scheme == "tls":
        if args.get("ssl_context") is None:
            raise _NoScheduler("{address}: tls:// needs Dask's TLS configuration (distributed.comm.tls.ca-file, "
                               "client.cert and client.key), and none is set")
        # the connection goes to an address resolved here; the certificate is checked against Dask's CA, not a name
        # (distributed.security.Security._get_tls_context sets check_hostname = False)
    return args


def _resolve(host: str, port: int, deadline: float) -> list[str]:
    """The IP addresses of ``host``, resolved on a daemon thread within the deadline (getaddrinfo has no time-out
    of its own), or _NoScheduler."""
    found: list = []

    def resolve() -> None:
        try:
            found.append(socket.getaddrinfo(host, port, type=socket.SOCK_STREAM))
        except OSError as exc:
            found.append(exc)

    resolver = threading.Thread(target=resolve, name="entryguide-resolve", daemon=True)
    resolver.start()
    resolver.join(max(0.0, deadline - time.monotonic()))
    if not found:
        raise _NoScheduler("cannot reach a Dask scheduler at {address} (the host name was not resolved within "
                           "{timeout} s)")
    if isinstance(found[0], OSError):
        raise _NoScheduler("cannot reach a Dask scheduler at {address} (unknown host: "
                           f"{found[0].strerror or found[0]})")
    return list(dict.fromkeys(where[0] for *_, where in found[0]))


def _on_a_loop_of_its_own(coroutine, deadline: float):
    """The result of ``coroutine`` run on an event loop of its own in a daemon thread: the caller's thread may run
    a loop already (Jupyter), and a thread left behind never holds the interpreter's exit."""
    outcome: list = []

    def run() -> None:
        try:
            outcome.append((True, asyncio.run(coroutine)))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            outcome.append((False, exc))

    thread = threading.Thread(target=run, name="entryguide-probe", daemon=True)
    thread.start()
    thread.join(max(0.0, deadline - time.monotonic()) + 1.0)  # every step has the deadline: a margin only
    if not outcome:
        raise _NoScheduler("no Dask scheduler answered at {address} within {timeout} s (‹scheduler_timeout› sets "
                           "the wait)")
    ok, value = outcome[0]
    if not ok:
        raise value
    return value


async def _wait(awaitable, seconds: float):
    """``await awaitable`` for at most ``seconds`` (TimeoutError after them)."""
    return await asyncio.wait_for(awaitable, max(0.0, seconds))


async def _within(awaitable, deadline: float, late: str):
    """``await awaitable`` before the deadline, or _NoScheduler(late)."""
    try:
        return await _wait(awaitable, deadline - time.monotonic())
    except TimeoutError:
        raise _NoScheduler(late) from None


async def _ask_identity(scheme: str, places: list[str], port: int, args: dict, deadline: float):
    """The server's reply to an ``identity`` request, once it has sent a Dask handshake."""
    comm = await _open(scheme, places, port, args, deadline)
    try:
        # distributed.comm.core.connect reads the handshake unbounded (module docstring): read here, bounded, from
        # the tornado IOStream under distributed.comm.tcp.TCP (its attribute ``stream``), which comm.read reads next
        await _read_handshake(comm.stream, deadline, scheme)
        try:
            await comm.write(comm.handshake_info())  # our half of the handshake, as connect() writes it
            await comm.write({"op": "identity", "reply": True})
            return await _within(comm.read(), deadline, "no Dask scheduler answered at {address} within "
                                 "{timeout} s (the server sent a Dask handshake and no identity; "
                                 "‹scheduler_timeout› sets the wait)")
        except _NoScheduler:
            raise
        except Exception as exc:  # noqa: BLE001 - one line whatever the server did
            raise _NoScheduler("the server at {address} is not a Dask scheduler (after a Dask handshake: "
                               + _line(exc) + ")") from None
    finally:
        comm.abort()


async def _open(scheme: str, places: list[str], port: int, args: dict, deadline: float):
    """distributed's comm to the first of ``places`` that accepts (one attempt each, TLS handshake included),
    before the deadline; _NoScheduler otherwise."""
    connector = get_backend(scheme).get_connector()
    late = ("no Dask scheduler answered at {address} within {timeout} s (the connection was not accepted"
            + (" or its TLS handshake not answered" if scheme == "tls" else "")
            + "; ‹scheduler_timeout› sets the wait)")
    error: BaseException | None = None
    for ip in places:
        try:
            return await _within(connector.connect(unparse_host_port(ip, port), deserialize=False, **args), deadline,
                                 late)
        except _NoScheduler:
            raise
        except Exception as exc:  # noqa: BLE001 - sorted below
            tls = next((e for e in _causes(exc) if isinstance(e, ssl.SSLError)), None)
            if tls is not None:
                raise _NoScheduler("the server at {address} is not a Dask scheduler speaking TLS (" + _line(tls)
                                   + ")") from None
            if isinstance(exc, CommClosedError) and not str(exc) and exc.__cause__ is None:
                # distributed.comm.tcp.get_stream_address: the server closed the connection it had just accepted
                raise _NoScheduler("the server at {address} is not a Dask scheduler (it closed the connection "
                                   "unasked)") from None
            if scheme == "tls" and isinstance(exc, ValueError):  # tornado's start_tls: "IOStream is not idle"
                raise _NoScheduler("the server at {address} is not a Dask scheduler speaking TLS (it sent bytes "
                                   "before the TLS handshake)") from None
            if not isinstance(exc, OSError):  # e.g. distributed's require-encryption refusing tcp://
                raise _NoScheduler("cannot reach a Dask scheduler at {address} (" + _line(exc) + ")") from None
            error = exc  # refused or unreachable: the next address
    refused = any(isinstance(e, ConnectionRefusedError) for e in _causes(error))
    reason = next((e.strerror for e in _causes(error) if isinstance(e, OSError) and e.strerror), None)
    raise _NoScheduler("cannot reach a Dask scheduler at {address} ("
                       + ("connection refused" if refused else reason or _line(error)) + ")")


async def _read_handshake(stream, deadline: float, scheme: str) -> None:
    """Read the server's first frame from distributed's ``stream`` (a Dask listener writes its handshake first)
    and check that it is one: a length of at most MAX_HANDSHAKE_BYTES, then a msgpack map with a
    pickle-protocol, decoded as plain msgpack (no pickle); _NoScheduler saying what came instead."""
    silent = ("no Dask scheduler answered at {address} within {timeout} s (the server accepted the connection and "
              "sent nothing; ‹scheduler_timeout› sets the wait" + (", tls:// reaches a TLS scheduler)"
                                                                   if scheme == "tcp" else ")"))
    got = bytearray()
    await _read(stream, 8, got, deadline, silent)
    (size,) = struct.unpack("Q", got)  # distributed's frame length, native byte order
    if not 8 <= size <= MAX_HANDSHAKE_BYTES:
        more = await _peek(stream, deadline)
        raise _NoScheduler(f"the server at {{address}} is not a Dask scheduler (it sent {_shown(bytes(got) + more)})")
    await _read(stream, 8 + size, got, deadline)
    try:
        frames = unpack_frames(memoryview(got)[8:])  # struct only, bounded by the frame (tested)
        message = msgpack.unpackb(frames[0], use_list=False, raw=False, strict_map_key=False)
    except Exception:  # noqa: BLE001 - anything that does not decode is someone else's protocol
        message = None
    if not (isinstance(message, dict) and "pickle-protocol" in message):
        raise _NoScheduler(f"the server at {{address}} is not a Dask scheduler (it sent {_shown(bytes(got))})")


async def _read(stream, n: int, got: bytearray, deadline: float, silent: str | None = None) -> None:
    """Read from ``stream`` into ``got`` until it holds ``n`` bytes, before the deadline; _NoScheduler saying what
    came instead (``silent``: the text for nothing at all)."""
    while len(got) < n:
        try:
            got += await _wait(stream.read_bytes(n - len(got), partial=True), deadline - time.monotonic())
        except TimeoutError:
            if silent is not None and not got:
                raise _NoScheduler(silent) from None
            raise _NoScheduler("the server at {address} is not a Dask scheduler (it sent "
                               f"{_shown(bytes(got))} and then nothing within {{timeout}} s)") from None
        except StreamClosedError as exc:
            broke = getattr(exc, "real_error", None)
            said = ("broke the connection: " + (getattr(broke, "strerror", None) or _line(broke)) if broke is not None
                    else f"sent {_shown(bytes(got))} and closed the connection" if got
                    else "closed the connection unasked")
            raise _NoScheduler("the server at {address} is not a Dask scheduler (it " + said + ")") from None


async def _peek(stream, deadline: float) -> bytes:
    """What else the server sent at once (to show it), a few bytes at most."""
    try:
        return await _wait(stream.read_bytes(32, partial=True), min(PEEK_S, deadline - time.monotonic()))
    except Exception:  # noqa: BLE001 - nothing more, or closed: shown as it is
        return b""


def _causes(exc: BaseException | None):
    """``exc`` and the exceptions it was raised from."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        yield exc
        exc = exc.__cause__ or exc.__context__


def _line(exc: BaseException | None, limit: int = 160) -> str:
    return " ".join(str(exc).split())[:limit] or type(exc).__name__


def _shown(data: bytes, limit: int = 40) -> str:
    return repr(data[:limit]) + (" ..." if len(data) > limit else "")
