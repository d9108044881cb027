"""File systems for the output tests: real ones where this process may mount, else simulated.

Root may ``mount -t tmpfs`` (a second file system, a read-only one, a full one); anyone else
gets a faithful simulation by injected errors: a rename across the "mount point" fails with
EXDEV, creating anything on the "read-only" one fails with EROFS. Either way the test runs
(no skip), and ``request.node.user_properties`` records which it was. ``UVMS_TEST_NO_MOUNT=1``
forces the simulation (to test it where mounting works).

Also :func:`run_tool`, which runs one of the repository's scripts (the docs-table checks).
"""

from __future__ import annotations

import contextlib
import errno
import http.server
import importlib.util
import os
import subprocess
import sys
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest


def _mount(point: Path, options: str) -> bool:
    try:
        proc = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(point)],
            capture_output=True,
            timeout=20,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return proc.returncode == 0


def _umount(point: Path) -> None:
    subprocess.run(["umount", "-l", str(point)], capture_output=True, timeout=20, check=False)


@pytest.fixture(scope="session")
def can_mount(tmp_path_factory: pytest.TempPathFactory) -> bool:
    """Whether this process may mount a tmpfs (root on Linux, usually)."""
    if os.environ.get("UVMS_TEST_NO_MOUNT") == "1":
        return False
    probe = tmp_path_factory.mktemp("mount-probe")
    if not _mount(probe, "size=64k"):
        return False
    _umount(probe)
    return True


def _inside(path: Any, folder: Path) -> bool:
    real = os.path.realpath(os.fsdecode(path))
    return real == str(folder) or real.startswith(str(folder) + os.sep)


def _simulate_mount_point(monkeypatch: pytest.MonkeyPatch, point: Path) -> None:
    """Make ``point`` behave as a mount point: renames across it fail with EXDEV."""
    from uvms.io import atomic

    real_rename, real_replace = os.rename, os.replace

    def guarded(real: Callable[..., None]) -> Callable[..., None]:
        def move(src: Any, dst: Any, *args: Any, **kwargs: Any) -> None:
            if _inside(src, point) != _inside(dst, point):
                raise OSError(errno.EXDEV, os.strerror(errno.EXDEV), os.fsdecode(src))
            real(src, dst, *args, **kwargs)

        return move

    monkeypatch.setattr(os, "rename", guarded(real_rename))
    monkeypatch.setattr(os, "replace", guarded(real_replace))
    monkeypatch.setattr(atomic, "_renameat2", None)  # the exchange goes through os.rename
    real_points = atomic._mount_points
    monkeypatch.setattr(atomic, "_mount_points", lambda: real_points() | {str(point)})


def _simulate_read_only(monkeypatch: pytest.MonkeyPatch, point: Path) -> None:
    """Make creating anything inside ``point`` fail with EROFS."""
    real_mkdir, real_open = os.mkdir, os.open

    def mkdir(path: Any, *args: Any, **kwargs: Any) -> None:
        if _inside(os.path.dirname(os.path.abspath(os.fsdecode(path))), point):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), os.fsdecode(path))
        real_mkdir(path, *args, **kwargs)

    def open_(path: Any, flags: int, *args: Any, **kwargs: Any) -> int:
        if flags & os.O_CREAT and _inside(os.path.dirname(os.path.abspath(path)), point):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), os.fsdecode(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "mkdir", mkdir)
    monkeypatch.setattr(os, "open", open_)


@pytest.fixture
def other_fs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, can_mount: bool, request: Any
) -> Iterator[Path]:
    """An empty mount point of another file system (as ``docker -v $PWD/res:/res``)."""
    point = tmp_path / f"mnt-{uuid.uuid4().hex[:6]}"
    point.mkdir()
    if can_mount and _mount(point, "size=32m"):
        request.node.user_properties.append(("file_system", "real tmpfs"))
        yield point
        _umount(point)
    else:
        request.node.user_properties.append(("file_system", "simulated (EXDEV)"))
        _simulate_mount_point(monkeypatch, point)
        yield point


@pytest.fixture
def read_only_fs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, can_mount: bool, request: Any
) -> Iterator[Path]:
    """An empty, read-only mount point."""
    point = tmp_path / f"ro-{uuid.uuid4().hex[:6]}"
    point.mkdir()
    if can_mount and _mount(point, "ro,size=1m"):
        request.node.user_properties.append(("file_system", "real read-only tmpfs"))
        yield point
        _umount(point)
    else:
        request.node.user_properties.append(("file_system", "simulated (EROFS)"))
        _simulate_mount_point(monkeypatch, point)
        _simulate_read_only(monkeypatch, point)
        yield point


@pytest.fixture
def full_fs(tmp_path: Path, can_mount: bool) -> Iterator[Path | None]:
    """A mount point with 64 KiB of space (a full disk for a run's figures), or ``None``.

    ``None`` where this process cannot mount: the test then injects ENOSPC itself.
    """
    point = tmp_path / f"full-{uuid.uuid4().hex[:6]}"
    point.mkdir()
    if can_mount and _mount(point, "size=64k"):
        yield point
        _umount(point)
    else:
        yield None


# --------------------------------------------------------------------------- fake services

#: What a service that is not a Dask scheduler sends when a client connects.
GARBAGE: dict[str, bytes] = {
    "random-bytes": bytes(range(256)) * 16,
    "all-ones": b"\xff" * 64,
    "huge-frame-length": (1).to_bytes(8, "little") + (2**62).to_bytes(8, "little") + b"x" * 64,
    "short-frame": b"\x01\x00\x00",
    "http-reply": b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n",
    "ssh-banner": b"SSH-2.0-OpenSSH_9.6\r\n",
}


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        pass


class _Service:
    """A TCP service on a free local port, in a thread: ``kind`` says how it behaves.

    ``"http"`` is a real :class:`http.server.ThreadingHTTPServer` (it waits for a request
    line that never comes); ``"silent"`` accepts and says nothing; ``"closes"`` hangs up at
    once; a key of :data:`GARBAGE` sends those bytes.
    """

    def __init__(self, kind: str) -> None:
        import socket
        import threading

        self.kind = kind
        self._stop = threading.Event()
        self._conns: list[Any] = []
        #: Set when the first client connects (``connected_at``: its time.monotonic()), so a
        #: test can wait for "the client is waiting for the reply" instead of sleeping.
        self.connected = threading.Event()
        self.connected_at: float | None = None
        if kind == "http":
            service = self

            class _Server(http.server.ThreadingHTTPServer):
                def process_request(self, request: Any, client_address: Any) -> None:
                    service._mark_connected()
                    super().process_request(request, client_address)

            self.http = _Server(("127.0.0.1", 0), _QuietHandler)
            self.port = self.http.server_address[1]
            self.address = f"tcp://127.0.0.1:{self.port}"
            threading.Thread(target=self.http.serve_forever, daemon=True).start()
            return
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.address = f"tcp://127.0.0.1:{self.port}"
        threading.Thread(target=self._serve, daemon=True).start()

    def _mark_connected(self) -> None:
        import time

        if not self.connected.is_set():
            self.connected_at = time.monotonic()
            self.connected.set()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self._mark_connected()
            self._conns.append(conn)
            try:
                if self.kind == "closes":
                    conn.close()
                elif self.kind in GARBAGE:
                    conn.sendall(GARBAGE[self.kind])
                # "silent": accept and say nothing, like a port that waits for its own protocol
            except OSError:
                pass

    def close(self) -> None:
        self._stop.set()
        if self.kind == "http":
            self.http.shutdown()
            self.http.server_close()
            return
        for conn in self._conns:
            with contextlib.suppress(OSError):
                conn.close()
        with contextlib.suppress(OSError):
            self.sock.close()


@pytest.fixture
def service() -> Iterator[Callable[[str], _Service]]:
    """Start fake services: ``service("silent").address``; closed after the test."""
    started: list[_Service] = []

    def start(kind: str) -> _Service:
        if kind not in ("http", "silent", "closes", *GARBAGE):
            raise ValueError(f"no such fake service: {kind!r}")
        s = _Service(kind)
        started.append(s)
        return s

    yield start
    for s in started:
        s.close()


ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def load_script() -> Callable[[str], ModuleType]:
    """``load_script("benchmarks/bench_ab.py")``: a repository script (path relative to the
    repository) imported as a module in this process, without running its ``main``."""

    def load(script: str) -> ModuleType:
        path = ROOT / script
        spec = importlib.util.spec_from_file_location(path.stem, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


@pytest.fixture(scope="session")
def run_tool() -> Callable[..., subprocess.CompletedProcess[str]]:
    """``run_tool("tools/x.py", "--check", timeout=120)``: a repository script (path relative
    to the repository) in a fresh interpreter, from the repository, with ``MPLBACKEND=Agg``;
    its output captured as text."""

    def run(script: str, *args: str, timeout: float) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, str(ROOT / script), *args],
            capture_output=True,
            text=True,
            cwd=ROOT,
            env={**os.environ, "MPLBACKEND": "Agg"},
            timeout=timeout,
        )

    return run
