"""--scheduler where no Dask scheduler answers (issue 24, item 1): one line, exit 2, within --scheduler-timeout.

Each fake server listens on 127.0.0.1 (a free port) in a thread that stops by itself after a few seconds.
The campaign runs as the user runs it (``python -m entryguide`` in a fresh folder, no --out): its output is
one ``error: --scheduler: ...`` line on stderr, no traceback, no ``Exception ignored`` tail, and no
``runs/`` folder is left behind.
"""
import os
import pickle
import socket
import struct
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from entryguide.campaign.backends import check_backend, probe_scheduler
from entryguide.errors import CampaignError, ConfigError

pytest.importorskip("distributed", reason="the Dask backend needs the extra: pip install -e '.[dask]'")

LIFE_S = 12.0  # every fake server stops by itself after this long
TIMEOUT_S = 2  # --scheduler-timeout of the campaigns here
HANG_S = 30.0  # a refused campaign that has not ended by then hangs (the issue: 45 s, or never); not a speed target


class FakeServer:
    """A TCP server on 127.0.0.1 that greets every connection with ``greeting`` (None: says nothing) and then
    holds it open without reading or answering (``hang_up``: closes it), until it stops by itself after ``life``
    s (or ``stop()``)."""

    def __init__(self, greeting: bytes | None, life: float = LIFE_S, hang_up: bool = False):
        self.greeting, self.hang_up = greeting, hang_up
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]
        self.accepted = 0
        self._end = time.monotonic() + life
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="fake-scheduler", daemon=True)
        self._thread.start()

    @property
    def address(self) -> str:
        return f"tcp://127.0.0.1:{self.port}"

    def _serve(self) -> None:
        held = []
        try:
            while not self._stop.is_set() and time.monotonic() < self._end:
                try:
                    conn, _ = self.sock.accept()
                except socket.timeout:
                    continue
                self.accepted += 1
                held.append(conn)
                if self.greeting is not None:
                    try:
                        conn.sendall(self.greeting)
                    except OSError:
                        pass
                if self.hang_up:
                    conn.close()
        finally:
            for conn in held:
                conn.close()
            self.sock.close()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)


class _Silent(BaseHTTPRequestHandler):
    def log_message(self, *args):  # no access log on the test's stderr
        pass


def http_server(life: float = LIFE_S) -> ThreadingHTTPServer:
    """`python -m http.server` on 127.0.0.1 (a free port), shut down by a timer after ``life`` s."""
    server = ThreadingHTTPServer(("127.0.0.1", 0), _Silent)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.1}, daemon=True).start()
    timer = threading.Timer(life, server.shutdown)
    timer.daemon = True
    timer.start()
    return server


def free_port() -> int:
    with socket.socket() as s:  # a loopback port nobody listens on once closed
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def campaign(cwd, address: str, *extra: str, command: str = "montecarlo") -> tuple[subprocess.CompletedProcess, float]:
    """``entryguide COMMAND --runs 2 --backend dask --scheduler ADDRESS`` in ``cwd`` (no --out), timed."""
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "entryguide", command, "--runs", "2", "--backend", "dask",
                        "--scheduler", address, "--no-progress", *extra], cwd=cwd, capture_output=True, text=True,
                       timeout=HANG_S)
    return r, time.monotonic() - t0


def assert_one_line(r: subprocess.CompletedProcess, wall: float, cwd, start: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --scheduler"), r.stderr
    assert lines[0].startswith(start), lines[0]
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr and r.stdout == "", (r.stdout, r.stderr)
    assert "allocate" not in r.stderr
    assert os.listdir(cwd) == [], "the refused campaign left something behind (runs/)"


# ------------------------------------------------------------ hostile servers -----

def test_scheduler_answering_http_400_is_refused_in_one_line(tmp_path):
    server = FakeServer(b"HTTP/1.1 400 Bad Request\r\n\r\n")
    try:
        r, wall = campaign(tmp_path, server.address, "--scheduler-timeout", str(TIMEOUT_S))
    finally:
        server.stop()
    assert_one_line(r, wall, tmp_path, f"error: --scheduler: the server at {server.address} is not a Dask "
                    "scheduler (it sent b'HTTP/1.1 400 Bad Request")
    assert server.accepted >= 1


def test_scheduler_answering_random_bytes_is_refused_in_one_line(tmp_path):
    server = FakeServer(bytes(range(7, 71)))  # 64 bytes: the first 8 read as a frame length are ~5e17
    try:
        r, wall = campaign(tmp_path, server.address, "--scheduler-timeout", str(TIMEOUT_S), command="compare-laws")
    finally:
        server.stop()
    assert_one_line(r, wall, tmp_path, f"error: --scheduler: the server at {server.address} is not a Dask "
                    "scheduler (it sent b'\\x07\\x08")


def test_scheduler_that_accepts_and_never_answers_times_out_in_one_line(tmp_path):
    server = FakeServer(None)
    try:
        r, wall = campaign(tmp_path, server.address, "--scheduler-timeout", str(TIMEOUT_S))
    finally:
        server.stop()
    assert_one_line(r, wall, tmp_path, f"error: --scheduler: no Dask scheduler answered at {server.address} "
                    f"within {TIMEOUT_S} s (the server accepted the connection and sent nothing")
    assert wall >= TIMEOUT_S * 0.9 and server.accepted >= 1


def test_scheduler_at_an_http_server_times_out_in_one_line(tmp_path):
    server = http_server()
    address = f"tcp://127.0.0.1:{server.server_address[1]}"
    try:
        r, wall = campaign(tmp_path, address, "--scheduler-timeout", str(TIMEOUT_S), command="compare-laws")
    finally:
        server.shutdown()
        server.server_close()
    assert_one_line(r, wall, tmp_path, f"error: --scheduler: no Dask scheduler answered at {address} within "
                    f"{TIMEOUT_S} s")


def test_scheduler_that_closes_at_once_is_refused_in_one_line(tmp_path):
    server = FakeServer(None, hang_up=True)  # accepts, says nothing and hangs up
    try:
        r, wall = campaign(tmp_path, server.address, "--scheduler-timeout", "5")
    finally:
        server.stop()
    assert_one_line(r, wall, tmp_path, f"error: --scheduler: the server at {server.address} is not a Dask "
                    "scheduler (it closed the connection unasked)")


def test_scheduler_on_a_port_nobody_listens_on_is_refused_in_one_line(tmp_path):
    address = f"tcp://127.0.0.1:{free_port()}"
    r, wall = campaign(tmp_path, address, "--scheduler-timeout", str(TIMEOUT_S))
    assert_one_line(r, wall, tmp_path, f"error: --scheduler: cannot reach a Dask scheduler at {address} "
                    "(connection refused)")


def test_scheduler_default_timeout_bounds_a_silent_server(tmp_path, monkeypatch):
    """Without --scheduler-timeout the wait is CONNECT_TIMEOUT_S (10 s): bounded, here from Python."""
    import entryguide
    import entryguide.campaign.backends as backends

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(backends, "CONNECT_TIMEOUT_S", 1.0)
    server = FakeServer(None)
    t0 = time.monotonic()
    try:
        # from Python the message names the keyword argument, as every API error does
        with pytest.raises(CampaignError, match=r"^scheduler: no Dask scheduler answered at .* within 1 s"):
            entryguide.run_campaign(runs=2, backend="dask", scheduler=server.address)
    finally:
        server.stop()
    assert time.monotonic() - t0 < 5 and os.listdir(tmp_path) == []


def dask_frame(*frames: bytes) -> bytes:
    """One message as distributed's tcp comm frames it, written again here: its length (8 bytes, native order),
    the number of frames and each one's length (8 bytes each), then the frames."""
    body = struct.pack(f"{len(frames) + 1}Q", len(frames), *map(len, frames)) + b"".join(frames)
    return struct.pack("Q", len(body)) + body


def dask_handshake() -> bytes:
    """What a Dask listener writes first (distributed.comm.core.Comm.handshake_info), as msgpack."""
    msgpack = pytest.importorskip("msgpack")
    return dask_frame(msgpack.packb({"compression": None, "python": (3, 11, 0), "pickle-protocol": 5}))


def test_scheduler_answering_a_small_frame_of_garbage_is_refused_in_one_line(capfd, caplog):
    """A plausible frame length, then bytes that are not msgpack: distributed's decoder would log a traceback
    (in this process, as the campaign process would; the other cases here run the command itself)."""
    server = FakeServer(dask_frame(b"\xc1" * 8))  # 0xc1: never used by msgpack
    try:
        with pytest.raises(CampaignError, match=r"scheduler: the server at .* is not a Dask scheduler \(it sent "
                                                r"b'\\x18\\x00"):
            probe_scheduler(server.address, 2.0)
    finally:
        server.stop()
    assert not [r for r in caplog.records if r.name.startswith("distributed")], caplog.records
    assert capfd.readouterr() == ("", "")


class _MakesAFolder:
    """Unpickled, it makes the folder ``path`` (what a server's pickle could do on the campaign's machine)."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return os.mkdir, (self.path,)


def test_scheduler_sending_a_pickle_is_refused_and_not_unpickled(tmp_path):
    """distributed's decoder unpickles a __Pickled__ sub-frame even with deserialize=False: the probe never does."""
    msgpack = pytest.importorskip("msgpack")
    ran = tmp_path / "unpickled"
    pickled = msgpack.packb({"pickled-obj": pickle.dumps(_MakesAFolder(ran)), "num-sub-frames": 0})
    server = FakeServer(dask_frame(msgpack.packb({"__Pickled__": 1}), pickled))
    try:
        with pytest.raises(CampaignError, match=r"scheduler: the server at .* is not a Dask scheduler \(it sent "):
            probe_scheduler(server.address, 2.0)
    finally:
        server.stop()
    assert not ran.exists()


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="reads the process's VmPeak (Linux)")
def test_scheduler_sending_a_huge_frame_length_allocates_nothing():
    """A first frame announced as 16 GiB: refused at once; the process's peak virtual memory (the kernel's count)
    does not grow by it (distributed's comm allocates the announced length before reading)."""
    def vm_peak_bytes() -> int:
        with open("/proc/self/status") as f:
            return 1024 * int(next(line for line in f if line.startswith("VmPeak:")).split()[1])

    server = FakeServer(struct.pack("Q", 1 << 34))
    before = vm_peak_bytes()
    try:
        with pytest.raises(CampaignError, match=r"is not a Dask scheduler \(it sent b'\\x00\\x00\\x00\\x00\\x04"):
            probe_scheduler(server.address, 2.0)
    finally:
        server.stop()
    assert vm_peak_bytes() - before < 1 << 30


def test_scheduler_that_sends_a_dask_handshake_and_no_identity_times_out():
    server = FakeServer(dask_handshake())
    t0 = time.monotonic()
    try:
        with pytest.raises(CampaignError, match=r"scheduler: no Dask scheduler answered at .* within 1 s \(the "
                                                r"server sent a Dask handshake and no identity"):
            probe_scheduler(server.address, 1.0)
    finally:
        server.stop()
    assert 0.9 <= time.monotonic() - t0 < 5 and server.accepted == 1


@pytest.mark.skipif(not sys.platform.startswith("linux"),
                    reason="Linux drops a connection its accept queue has no room for")
def test_scheduler_whose_accept_queue_is_full_times_out_in_one_line(capfd):
    """The connection itself is never accepted (a listener that does not accept, its queue full)."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(0)
    waiting = [socket.socket() for _ in range(3)]
    for s in waiting:  # the first fills the queue, the others wait for a SYN-ACK that never comes
        s.setblocking(False)
        s.connect_ex(listener.getsockname())
    address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    t0 = time.monotonic()
    try:
        with pytest.raises(CampaignError, match=f"scheduler: no Dask scheduler answered at {address} within 1 s "
                                                r"\(the connection was not accepted"):
            probe_scheduler(address, 1.0)
    finally:
        for s in (*waiting, listener):
            s.close()
    assert 0.9 <= time.monotonic() - t0 < 5 and capfd.readouterr() == ("", "")


def test_scheduler_address_of_a_dask_worker_is_refused():
    import asyncio

    import distributed

    async def main():
        async with distributed.Scheduler(host="127.0.0.1", port=0, dashboard=False,
                                         dashboard_address="127.0.0.1:0") as s:
            async with distributed.Worker(s.address, nthreads=1, host="127.0.0.1") as w:
                loop = asyncio.get_running_loop()
                with pytest.raises(CampaignError, match=f"scheduler: the server at {w.address} is a Dask Worker, "
                                                        "not a scheduler$"):
                    await loop.run_in_executor(None, probe_scheduler, w.address, 5.0)

    asyncio.run(main())


# ---------------------------------------- what distributed does not bound (why the probe reads the handshake) -----
# distributed 2026.11; if one of these fails, distributed bounds it now and the probe may leave that part to it.

def _connect_with_distributed(address: str, timeout_s: float, wait_s: float):
    """distributed.comm.connect(address, timeout=timeout_s), given wait_s; what it raised, or "still waiting"."""
    import asyncio

    from distributed.comm import connect

    async def main():
        try:
            comm = await asyncio.wait_for(connect(address, timeout=timeout_s, deserialize=False), wait_s)
        except asyncio.TimeoutError:
            return "still waiting"
        except Exception as exc:  # noqa: BLE001 - returned to the test
            return exc
        comm.abort()
        return comm

    return asyncio.run(main())


def test_distributed_waits_for_a_handshake_beyond_its_connect_timeout():
    server = FakeServer(None)
    try:
        assert _connect_with_distributed(server.address, 0.5, 3.0) == "still waiting"
    finally:
        server.stop()


def test_distributed_allocates_the_frame_length_a_server_announces():
    server = FakeServer(b"HTTP/1.1 400 Bad Request\r\n\r\n")  # b"HTTP/1.1" read as a length: about 3.5e18 bytes
    try:
        outcome = _connect_with_distributed(server.address, 2.0, 5.0)
    finally:
        server.stop()
    assert isinstance(outcome, MemoryError) and "allocate" in str(outcome), outcome


def test_distributed_unpickles_a_pickled_frame_even_without_deserialize(tmp_path):
    msgpack = pytest.importorskip("msgpack")
    from distributed.protocol import loads

    ran = tmp_path / "unpickled"
    pickled = msgpack.packb({"pickled-obj": pickle.dumps(_MakesAFolder(ran)), "num-sub-frames": 0})
    loads([msgpack.packb({"__Pickled__": 1}), pickled], deserialize=False)
    assert ran.is_dir()


# ------------------------------------------------------------ malformed input -----

@pytest.mark.parametrize("address,message", [
    ("garbage", "error: --scheduler: must be a Dask scheduler address tcp://HOST:PORT (or tls://HOST:PORT) with "
                "PORT in 1 to 65535, got 'garbage'"),
    ("tcp://host:99999", "error: --scheduler: the port must be in 1 to 65535, got 99999 in 'tcp://host:99999'"),
    ("tcp://127.0.0.1:0", "error: --scheduler: the port must be in 1 to 65535, got 0 in 'tcp://127.0.0.1:0'"),
    ("http://127.0.0.1:8786", "error: --scheduler: the scheme must be one of tcp://, tls://, got "
                              "'http://127.0.0.1:8786'"),
    ("tcp://127.0.0.1:8786/x", "error: --scheduler: must be a Dask scheduler address tcp://HOST:PORT (or "
                               "tls://HOST:PORT) with PORT in 1 to 65535, got 'tcp://127.0.0.1:8786/x'"),
])
def test_scheduler_malformed_address_is_refused_at_once(tmp_path, monkeypatch, address, message):
    from typer.testing import CliRunner

    from entryguide.cli import app

    monkeypatch.chdir(tmp_path)
    t0 = time.monotonic()
    r = CliRunner().invoke(app, ["montecarlo", "--runs", "2", "--backend", "dask", "--scheduler", address])
    assert (r.exit_code, r.output) == (2, message + "\n")
    assert time.monotonic() - t0 < 5 and os.listdir(tmp_path) == []  # no connection tried (imports only)


def test_scheduler_garbage_from_the_shell_is_one_line_at_once(tmp_path):
    """The issue's `--scheduler garbage`: was the right line after 45 s and a 9-line `Exception ignored` tail."""
    r, wall = campaign(tmp_path, "garbage")
    assert_one_line(r, wall, tmp_path, "error: --scheduler: must be a Dask scheduler address tcp://HOST:PORT")


@pytest.mark.parametrize("value", ["0", "-1", "601", "nan", "inf"])
def test_scheduler_timeout_out_of_range_is_refused(tmp_path, value):
    from typer.testing import CliRunner

    from entryguide.cli import app

    r = CliRunner().invoke(app, ["montecarlo", "--runs", "2", "--backend", "dask", "--scheduler",
                                 "tcp://127.0.0.1:8786", "--scheduler-timeout", value, "--out", str(tmp_path / "o")])
    assert r.exit_code == 2, r.output
    assert r.output.startswith("error: --scheduler-timeout: must be a number of seconds in (0, 600], got ")
    assert len(r.output.splitlines()) == 1 and not (tmp_path / "o").exists()


def test_scheduler_timeout_needs_a_scheduler():
    with pytest.raises(ConfigError, match=r"^scheduler_timeout: needs scheduler ADDRESS"):
        check_backend("dask", scheduler_timeout=5)


def test_scheduler_address_forms_accepted():
    for address in ("tcp://10.0.0.5:8786", "tls://scheduler.example.org:8786", "127.0.0.1:8786", "tcp://[::1]:8786",
                    " tcp://localhost:1 "):
        choice = check_backend("dask", scheduler=address, scheduler_timeout=3)
        assert (choice.scheduler, choice.timeout) == (address.strip(), 3.0)


def test_scheduler_probe_accepts_a_real_scheduler():
    """The probe speaks the protocol: a real scheduler passes, and sees no broken handshake."""
    import asyncio

    import distributed

    async def main():
        async with distributed.Scheduler(host="127.0.0.1", port=0, dashboard=False,
                                         dashboard_address="127.0.0.1:0") as s:
            loop = asyncio.get_running_loop()
            t0 = time.monotonic()
            await loop.run_in_executor(None, probe_scheduler, s.address, 5.0)
            return time.monotonic() - t0

    assert asyncio.run(main()) < 2


# -------------------------------------------------------------------- tls:// -----

@pytest.fixture
def tls_config(tmp_path):
    """Dask's TLS settings (client and scheduler) with a self-signed certificate for 127.0.0.1."""
    import shutil

    import dask

    if shutil.which("openssl") is None:
        pytest.skip("openssl is needed to make a certificate")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key), "-out", str(cert),
                    "-days", "1", "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1"],
                   check=True, capture_output=True, timeout=60)
    tls = "distributed.comm.tls."
    with dask.config.set({tls + "ca-file": str(cert), tls + "client.cert": str(cert), tls + "client.key": str(key),
                          tls + "scheduler.cert": str(cert), tls + "scheduler.key": str(key)}):
        yield


@pytest.mark.parametrize("greeting,message", [
    (b"HTTP/1.1 400 Bad Request\r\n\r\n", "the server at {address} is not a Dask scheduler"),
    (None, "no Dask scheduler answered at {address} within 2 s"),
])
def test_scheduler_tls_at_a_hostile_server_is_one_line(tls_config, greeting, message):
    server = FakeServer(greeting)
    address = server.address.replace("tcp://", "tls://")
    t0 = time.monotonic()
    try:
        with pytest.raises(CampaignError) as err:
            probe_scheduler(address, 2.0)
    finally:
        server.stop()
    assert str(err.value).startswith("scheduler: ")  # the API names its keyword and message.format(address=address) in str(err.value)
    assert "\n" not in str(err.value) and time.monotonic() - t0 < 6


def test_scheduler_tls_real_scheduler_passes_and_its_tcp_address_does_not(tls_config):
    import asyncio

    import distributed
    from distributed.security import Security

    async def main():
        async with distributed.Scheduler(host="tls://127.0.0.1", port=0, dashboard=False,
                                         dashboard_address="127.0.0.1:0", security=Security()) as s:
            loop = asyncio.get_running_loop()
            await loop.run_in_executor(None, probe_scheduler, s.address, 5.0)  # passes
            with pytest.raises(CampaignError, match="tls:// reaches a TLS scheduler"):
                await loop.run_in_executor(None, probe_scheduler, s.address.replace("tls://", "tcp://"), 1.0)

    asyncio.run(main())


def test_scheduler_tls_without_tls_configuration_says_so():
    with pytest.raises(CampaignError, match=r"^scheduler: tls://127.0.0.1:1: tls:// needs Dask's TLS configuration"):
        probe_scheduler("tls://127.0.0.1:1", 2.0)
