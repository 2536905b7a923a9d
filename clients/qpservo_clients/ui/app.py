"""`UIApp`: one running UI server (Zenoh feed, frame encoder, HTTP server) on a session."""

from __future__ import annotations

import threading

import zenoh

from qpservo.errors import InvalidConfigError
from qpservo.transport import namespace
from qpservo_clients.client import ServoClient
from qpservo_clients.ui.actions import Actions
from qpservo_clients.ui.feed import Feed
from qpservo_clients.ui.frames import FrameEncoder
from qpservo_clients.ui.hub import Hub
from qpservo_clients.ui.server import UIServer


class UIApp:
    """Serves the page for robot `name` on `host:port` (port 0: a free one) until `close`;
    with `operator_token`, only actions that carry it run."""

    def __init__(self, session: zenoh.Session, name: str, host: str = "127.0.0.1", port: int = 0,
                 fps: float = 15.0, jpeg_quality: int = 80, operator_token: str | None = None) -> None:
        if not 0.5 <= fps <= 60:
            raise InvalidConfigError(f"fps must be in [0.5, 60], got {fps}")
        if not 1 <= jpeg_quality <= 100:
            raise InvalidConfigError(f"JPEG quality must be in [1, 100], got {jpeg_quality}")
        self.ns = namespace(name)
        self.hub = Hub()
        self.feed = Feed(session, self.ns, self.hub)
        self.encoder = FrameEncoder(self.feed, self.hub, fps=fps, quality=jpeg_quality)
        self.client = ServoClient(name, session=session)
        try:
            self.server = UIServer((host, port), self.hub, Actions(self.feed, self.client), self.ns,
                                   operator_token)
        except OSError as exc:
            self.close()
            raise InvalidConfigError(f"cannot listen on {host}:{port}: {exc}") from exc
        self._thread = threading.Thread(target=self.server.serve_forever, kwargs={"poll_interval": 0.2},
                                        name="ui-http", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        return self.server.url()

    def close(self) -> None:
        """Stop serving and undeclare everything (the session stays open)."""
        server = getattr(self, "server", None)
        if server is not None:
            server.closing.set()
            server.shutdown()
            server.server_close()
        self.encoder.close()
        self.client.close()
        self.feed.close()
