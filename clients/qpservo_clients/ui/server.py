"""`UIServer`: the page's HTTP side (standard library only), bound to 127.0.0.1 by default.

    GET  /                     index.html (then app.js, style.css, from the package's web/)
    GET  /events               server-sent events: `frame` (JPEG, base64), `status`,
                               `cameras` (sizes, K, F), `targets` (active + queue),
                               `rejected` ({ns}/errors and the UI server's own)
    GET  /api/state            the latest status, cameras and targets as one JSON object
    POST /api/{action}         target | gripper | stop | resume | clear_queue (JSON body);
                               200 `{"ok": true, ...}` or 400 `{"ok": false, "error": reason}`;
                               with an operator token (`qpservo ui --secure`), 401
                               `{"ok": false, "token_required": true, ...}` unless header
                               `X-QPServo-Token` carries it (the page asks for it)

Each browser connection has its own thread (`ThreadingHTTPServer`); an events stream
sends only the newest value of each item when it gets to write (see `Hub`), so a slow
browser drops frames instead of queueing them.
"""

from __future__ import annotations

import hmac
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any

from qpservo.errors import InvalidInputError
from qpservo.messages import encode
from qpservo_clients.ui.actions import Actions
from qpservo_clients.ui.hub import Hub

MAX_BODY_BYTES = 65536
TOKEN_HEADER = "X-QPServo-Token"
KEEPALIVE_S = 10.0
STATIC = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/index.html": ("index.html", "text/html; charset=utf-8"),
    "/app.js": ("app.js", "text/javascript; charset=utf-8"),
    "/style.css": ("style.css", "text/css; charset=utf-8"),
}


def web_file(name: str) -> bytes:
    """A file of the page (clients/qpservo_clients/ui/web/)."""
    return (resources.files("qpservo_clients.ui") / "web" / name).read_bytes()


class UIServer(ThreadingHTTPServer):
    """HTTP server holding the `Hub` to stream from and the `Actions` to run."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, address: tuple[str, int], hub: Hub, actions: Actions, ns: str,
                 operator_token: str | None = None) -> None:
        super().__init__(address, Handler)
        self.hub, self.actions, self.ns = hub, actions, ns
        self.operator_token = operator_token
        """When set, every operator action must carry it (`TOKEN_HEADER`)."""
        self.closing = threading.Event()

    def authorised(self, offered: str | None) -> bool:
        """Whether an action offering `offered` may run (constant-time comparison)."""
        if self.operator_token is None:
            return True
        return offered is not None and hmac.compare_digest(offered.encode(), self.operator_token.encode())

    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host!s}:{port}/"


class Handler(BaseHTTPRequestHandler):
    server: UIServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:  # quiet: one line per frame would flood
        pass

    # ------------------------------------------------------------------ GET
    def do_GET(self) -> None:
        path = self.path.split("?", 1)[0]
        if path in STATIC:
            name, content_type = STATIC[path]
            self._send(HTTPStatus.OK, web_file(name), content_type)
        elif path == "/events":
            self._stream_events()
        elif path == "/api/state":
            hub = self.server.hub
            state = {"ns": self.server.ns, "status": hub.get("status"), "cameras": hub.get("cameras"),
                     "targets": hub.get("targets"), "errors": hub.events("rejected")[-20:]}
            self._send_json(HTTPStatus.OK, state)
        else:
            self._send_json(HTTPStatus.NOT_FOUND, {"ok": False, "error": f"no page {path}"})

    def _stream_events(self) -> None:
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        hub, seen = self.server.hub, 0
        try:
            self._write_event("hello", {"ns": self.server.ns})
            while not self.server.closing.is_set():
                seen, changes = hub.changes_since(seen, timeout_s=KEEPALIVE_S)
                if not changes:
                    self.wfile.write(b": keepalive\n\n")
                for name, value in changes:
                    self._write_event(name.split(":", 1)[0], value)
                self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError, TimeoutError):
            return  # the browser went away

    def _write_event(self, event: str, value: Any) -> None:
        self.wfile.write(b"event: " + event.encode() + b"\ndata: " + encode(value) + b"\n\n")

    # ------------------------------------------------------------------ POST
    def do_POST(self) -> None:
        path = self.path.split("?", 1)[0]
        if not path.startswith("/api/"):
            self._send_json(HTTPStatus.NOT_FOUND, {"ok": False, "error": f"no action at {path}"})
            return
        try:
            length = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            length = -1
        if not 0 <= length <= MAX_BODY_BYTES:
            self._send_json(HTTPStatus.BAD_REQUEST, {"ok": False, "error": f"body must be 0 to {MAX_BODY_BYTES} bytes"})
            self.close_connection = True
            return
        body = self.rfile.read(length)
        if not self.server.authorised(self.headers.get(TOKEN_HEADER)):
            self._send_json(HTTPStatus.UNAUTHORIZED, {"ok": False, "token_required": True,
                                                      "error": "this action needs the operator token "
                                                               "(DIR/operator.token of `qpservo secure init DIR`)"})
            return
        try:
            answer = self.server.actions.dispatch(path.removeprefix("/api/"), body)
        except InvalidInputError as exc:
            self._send_json(HTTPStatus.BAD_REQUEST, {"ok": False, "error": str(exc)})
            return
        self._send_json(HTTPStatus.OK, answer)

    # ------------------------------------------------------------------ replies
    def _send_json(self, status: HTTPStatus, value: Any) -> None:
        self._send(status, encode(value), "application/json")

    def _send(self, status: HTTPStatus, body: bytes, content_type: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)
