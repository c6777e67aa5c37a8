"""The NMEA gateway's sockets, ROS-free: UDP and TCP endpoints, line framing, bounded buffers; no thread.

An endpoint is ``udp://HOST:PORT`` or ``tcp://HOST:PORT`` (:func:`endpoint`):

* **UDP**: every sentence goes to HOST:PORT in a datagram of its own (what a plotter's UDP input
  listens for); the gateway listens for input on PORT + 1, bound to HOST when HOST is a loopback
  address (the default 127.0.0.1: nothing from another machine), else to every interface.
* **TCP**: the gateway listens on HOST:PORT (a plotter's TCP client connects to it); every client
  gets the sentences, and what a client sends is input. At most ``max_clients`` at once: more are
  closed at their connection. A client that does not read (its unsent output beyond
  :data:`MAX_UNSENT`) is dropped: a stalled reader must not grow the gateway.

Reading is bounded: :meth:`NmeaSockets.lines` reads only when the lines read before are used up, and
cuts a line longer than a sentence may be (82 characters) at that length: it yields
:class:`Overlong` for it once and drops its bytes up to the next line end, so a 100 kB line or
binary garbage without line ends costs its recv calls and nothing more. All sockets are
non-blocking; the caller polls (the gateway node, from its timer).
"""

from __future__ import annotations

import errno
import ipaddress
import selectors
import socket
from collections import deque
from dataclasses import dataclass, field
from typing import Iterator, Union
from urllib.parse import urlsplit

from ship_nmea.sentence import MAX_LINE

#: Bytes of output waiting for one TCP client beyond which it is dropped (some 10 s of the stream at 1x).
MAX_UNSENT = 256 * 1024
#: Bytes read per recv call.
READ_BYTES = 65536
#: Largest UDP datagram [bytes].
DATAGRAM = 65535


@dataclass(frozen=True)
class Endpoint:
    """``udp://HOST:PORT`` or ``tcp://HOST:PORT``."""

    scheme: str
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.scheme}://{self.host}:{self.port}"

    @property
    def loopback(self) -> bool:
        try:
            return ipaddress.ip_address(socket.gethostbyname(self.host)).is_loopback
        except (OSError, ValueError):
            return False


def endpoint(text: str) -> Endpoint:
    """An endpoint from its URL (bringup's ``--nmea``).

    Raises
    ------
    ValueError
        Naming what was expected: ``udp://`` or ``tcp://``, a host, a port 1..65534 (UDP: the port after it is the input's).
    """
    expected = "expected udp://HOST:PORT or tcp://HOST:PORT, e.g. udp://127.0.0.1:10110"
    parts = urlsplit(text)
    if parts.scheme not in ("udp", "tcp") or not parts.hostname or parts.path not in ("", "/") or parts.query or parts.fragment:
        raise ValueError(f"{text!r}: {expected}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if port is None or not 1 <= port <= 65534:
        raise ValueError(f"{text!r}: a port 1..65534 is needed; {expected}")
    return Endpoint(parts.scheme, parts.hostname, port)


def endpoint_arg(text: str) -> Endpoint:
    """:func:`endpoint` for argparse's ``type=``: its message on the command line's error line."""
    import argparse

    try:
        return endpoint(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


@dataclass(frozen=True)
class Overlong:
    """What :meth:`NmeaSockets.lines` yields for a line longer than a sentence may be: its bytes when cut (83)."""

    size: int


@dataclass
class _Reader:
    """Framing of one input stream: lines, with an overlong line cut and dropped to its end."""

    peer: object
    partial: bytearray = field(default_factory=bytearray)
    dropping: int = 0  # bytes of an overlong line dropped so far (0: not dropping)

    def feed(self, data: bytes, out: deque, end_is_line: bool = False) -> None:
        start = 0
        while start < len(data):
            lf = data.find(b"\n", start)
            chunk = data[start:] if lf < 0 else data[start:lf + 1]
            start = len(data) if lf < 0 else lf + 1
            if self.dropping:
                self.dropping += len(chunk)
                if lf >= 0:
                    self.dropping = 0
                continue
            self.partial += chunk[:MAX_LINE + 1 - len(self.partial)]  # never more than a sentence and one byte
            if len(self.partial) > MAX_LINE:
                out.append((self.peer, Overlong(len(self.partial))))
                self.partial = bytearray()
                self.dropping = 0 if lf >= 0 else 1
            elif lf >= 0:
                out.append((self.peer, bytes(self.partial)))
                self.partial = bytearray()
        if end_is_line and self.partial:  # a datagram ends its last line
            out.append((self.peer, bytes(self.partial)))
            self.partial = bytearray()
        if end_is_line:
            self.dropping = 0


@dataclass
class _Client:
    sock: socket.socket
    reader: _Reader
    unsent: bytearray = field(default_factory=bytearray)


class NmeaSockets:
    """The endpoints' sockets: :meth:`send` the output, :meth:`lines` the input.

    Parameters
    ----------
    endpoints : sequence of Endpoint
    max_clients : int
        TCP clients at once (per TCP endpoint).

    Raises
    ------
    ValueError
        An endpoint that cannot be opened (its address in use, not this host's), named in one line.
    """

    def __init__(self, endpoints, max_clients: int = 8):
        self.max_clients = max_clients
        self.selector = selectors.DefaultSelector()
        self.udp_out: list[tuple[socket.socket, tuple[str, int]]] = []
        self.clients: dict[socket.socket, _Client] = {}
        self.servers: dict[socket.socket, Endpoint] = {}
        self.pending: deque = deque()
        self.stats = {"lines_sent": 0, "datagrams_dropped": 0, "clients_accepted": 0, "clients_refused": 0, "clients_dropped": 0,
                      "bytes_read": 0}
        self._udp_readers: dict[tuple, _Reader] = {}
        for e in endpoints:
            try:
                self._open(e)
            except OSError as exc:
                self.close()
                reason = "the address is in use" if exc.errno == errno.EADDRINUSE else exc.strerror or str(exc)
                raise ValueError(f"--nmea {e}: cannot open it ({reason})") from None

    def _open(self, e: Endpoint) -> None:
        if e.scheme == "udp":
            out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            out.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)  # a LAN's broadcast address is a usual target
            out.setblocking(False)
            self.udp_out.append((out, (e.host, e.port)))
            listen = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            listen.bind((e.host if e.loopback else "0.0.0.0", e.port + 1))
            listen.setblocking(False)
            self.selector.register(listen, selectors.EVENT_READ, "udp")
        else:
            server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            server.bind((e.host, e.port))
            server.listen(self.max_clients)
            server.setblocking(False)
            self.servers[server] = e
            self.selector.register(server, selectors.EVENT_READ, "accept")

    # ---- output --------------------------------------------------------------------------
    def send(self, lines: list[str]) -> None:
        """The lines to every UDP target (a datagram each) and every TCP client (its buffer, flushed at once if it can take it)."""
        if not lines:
            return
        self.stats["lines_sent"] += len(lines)
        for sock, target in self.udp_out:
            for line in lines:
                try:
                    sock.sendto(line.encode("ascii"), target)
                except OSError:  # nobody listening (ECONNREFUSED on loopback), a full buffer: UDP may lose a datagram
                    self.stats["datagrams_dropped"] += 1
        if self.clients:
            data = "".join(lines).encode("ascii")
            for client in list(self.clients.values()):
                client.unsent += data
                self._flush(client)

    def _flush(self, client: _Client) -> None:
        try:
            while client.unsent:
                n = client.sock.send(client.unsent)
                del client.unsent[:n]
        except BlockingIOError:
            pass
        except OSError:
            self._drop(client)
            return
        if len(client.unsent) > MAX_UNSENT:
            self._drop(client)

    def _drop(self, client: _Client) -> None:
        self.stats["clients_dropped"] += 1
        self._close_client(client.sock)

    def _close_client(self, sock: socket.socket) -> None:
        self.clients.pop(sock, None)
        try:
            self.selector.unregister(sock)
        except (KeyError, ValueError):
            pass
        sock.close()

    # ---- input ---------------------------------------------------------------------------
    def lines(self, max_reads: int = 64) -> Iterator[tuple[object, Union[bytes, Overlong]]]:
        """``(peer, line)`` for what has come in: a line's bytes with its line end, or an :class:`Overlong`.

        Reads from the sockets only when the lines read before have been taken, so a caller that
        stops (its time budget spent) leaves the rest in the kernel's buffers; and at most
        ``max_reads`` rounds over the sockets per call (64 KiB each per socket), so a client that
        sends without a line end, faster than it is read, cannot keep the caller here.
        """
        for _ in range(max_reads):
            while self.pending:
                yield self.pending.popleft()
            if not self._read():
                return
        while self.pending:
            yield self.pending.popleft()

    def _read(self) -> bool:
        """One round over the ready sockets; whether anything came."""
        got = False
        for key, _ in self.selector.select(timeout=0):
            sock, kind = key.fileobj, key.data
            if kind == "accept":
                self._accept(sock)
            elif kind == "udp":
                try:
                    data, peer = sock.recvfrom(DATAGRAM)
                except OSError:
                    continue
                self.stats["bytes_read"] += len(data)
                reader = self._udp_readers.get(peer)
                if reader is None:
                    if len(self._udp_readers) > 64:
                        self._udp_readers.clear()
                    reader = self._udp_readers[peer] = _Reader(("udp",) + peer)
                reader.feed(data, self.pending, end_is_line=True)
                got = True
            elif kind == "tcp":
                client = self.clients[sock]
                try:
                    data = sock.recv(READ_BYTES)
                except BlockingIOError:
                    continue
                except OSError:
                    data = b""
                if not data:
                    self._close_client(sock)
                    continue
                self.stats["bytes_read"] += len(data)
                client.reader.feed(data, self.pending)
                got = True
        return got

    def _accept(self, server: socket.socket) -> None:
        try:
            sock, peer = server.accept()
        except OSError:
            return
        if len(self.clients) >= self.max_clients:
            self.stats["clients_refused"] += 1
            sock.close()
            return
        sock.setblocking(False)
        self.stats["clients_accepted"] += 1
        self.clients[sock] = _Client(sock, _Reader(("tcp",) + peer))
        self.selector.register(sock, selectors.EVENT_READ, "tcp")

    def flush(self) -> None:
        """Try again to send what TCP clients could not take yet."""
        for client in list(self.clients.values()):
            if client.unsent:
                self._flush(client)

    def close(self) -> None:
        for sock, _ in self.udp_out:
            sock.close()
        for key in list(self.selector.get_map().values()):
            try:
                key.fileobj.close()
            except OSError:
                pass
        self.selector.close()
        self.clients.clear()

