"""A real HTTP server on loopback for the downloader tests: static files with range requests,
plus hostile behaviours chosen per path (a dropped connection, a trickle, no Content-Length)."""

from __future__ import annotations

import hashlib
import http.server
import io
import tarfile
import threading
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import trimesh

from grasp_type_bench.objects.builtin import build_parts


def tgz(files: Mapping[str, bytes], *, infos: Mapping[str, dict] | None = None) -> bytes:
    """A .tgz of ``files`` (name -> bytes); ``infos`` sets TarInfo fields per name (mode, uid,
    type ...); a name in ``infos`` but not in ``files`` is a member without data (a folder)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        for name in dict.fromkeys([*(infos or {}), *files]):
            info = tarfile.TarInfo(name)
            for key, value in (infos or {}).get(name, {}).items():
                setattr(info, key, value)
            data = files.get(name)
            if data is not None:
                info.size = len(data)
                tar.addfile(info, io.BytesIO(data))
            else:
                tar.addfile(info)
    return buf.getvalue()


def mesh_archive(object_id: str, sub: str, mesh_name: str = "textured.obj") -> bytes:
    """A .tgz in the official layout: <id>/<sub>/<mesh_name> (+ a material file)."""
    mesh = trimesh.util.concatenate(build_parts("mustard_bottle"))
    return tgz(
        {
            f"{object_id}/{sub}/{mesh_name}": mesh.export(file_type="obj").encode(),
            f"{object_id}/{sub}/textured.mtl": b"newmtl material_0\n",
        }
    )


@dataclass
class Behaviour:
    """Hostile behaviours, by URL path."""

    drop_first: set[str] = field(default_factory=set)  # half the body, then close (once)
    trickle: set[str] = field(default_factory=set)  # one byte every 0.05 s
    no_length: set[str] = field(default_factory=set)  # no Content-Length, close-delimited
    bad_range: set[str] = field(default_factory=set)  # 206 from the wrong offset
    dropped: set[str] = field(default_factory=set)  # paths already dropped once


class _Handler(http.server.SimpleHTTPRequestHandler):
    log: list[tuple[str, str | None]]
    behaviour: Behaviour

    def log_message(self, *args: object) -> None:  # keep the test output clean
        pass

    def do_GET(self) -> None:
        self.log.append((self.path, self.headers.get("Range")))
        path = Path(self.translate_path(self.path))
        if not path.is_file():
            self.send_error(404)
            return
        data = path.read_bytes()
        rng = self.headers.get("Range")
        start = int(rng.removeprefix("bytes=").split("-")[0]) if rng else 0
        b = self.behaviour
        if start >= len(data) and rng:
            self.send_response(416)
            self.send_header("Content-Range", f"bytes */{len(data)}")
            self.send_header("Content-Length", "0")
            self.end_headers()
            return
        self.send_response(206 if rng else 200)
        if rng:
            shown = start + 1 if self.path in b.bad_range else start
            self.send_header("Content-Range", f"bytes {shown}-{len(data) - 1}/{len(data)}")
        if self.path not in b.no_length:
            self.send_header("Content-Length", str(len(data) - start))
        self.end_headers()
        body = data[start:]
        try:
            if self.path in b.drop_first and self.path not in b.dropped:
                b.dropped.add(self.path)
                self.wfile.write(body[: len(body) // 2])  # then the connection closes
            elif self.path in b.trickle:
                until = time.monotonic() + 20.0
                for i in range(len(body)):
                    if time.monotonic() > until:
                        break
                    self.wfile.write(body[i : i + 1])
                    self.wfile.flush()
                    time.sleep(0.05)
            else:
                self.wfile.write(body)
        except (BrokenPipeError, ConnectionResetError):  # the client gave up: fine
            pass


@dataclass
class Server:
    base: str
    www: Path
    log: list[tuple[str, str | None]]
    behaviour: Behaviour

    def put(self, rel: str, data: bytes) -> Path:
        path = self.www / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        return path

    def write_sums(self) -> None:
        sums = [
            f"{hashlib.sha256(p.read_bytes()).hexdigest()}  {p.relative_to(self.www).as_posix()}"
            for p in sorted(self.www.rglob("*.tgz"))
        ]
        (self.www / "SHA256SUMS").write_text("\n".join(sums) + "\n")


@contextmanager
def serve(www: Path) -> Iterator[Server]:
    """Serve ``www`` on 127.0.0.1 (a free port) until the block ends."""
    www.mkdir(parents=True, exist_ok=True)
    log: list = []
    behaviour = Behaviour()
    handler = type("H", (_Handler,), {"log": log, "behaviour": behaviour})
    httpd = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), lambda *a: handler(*a, directory=str(www))
    )
    thread = threading.Thread(
        target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
    )
    thread.start()
    try:
        yield Server(f"http://127.0.0.1:{httpd.server_address[1]}", www, log, behaviour)
    finally:
        httpd.shutdown()
        httpd.server_close()
