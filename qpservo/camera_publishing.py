"""What a stereo camera source puts on Zenoh: its images and its camera info.

Shared by every source (the simulator, `qpservo camera` on devices or files), so the
service sees one wire form (INTERFACE.md section 2):

    {ns}/camera/{side}/image   raw pixels, attachment `image_attachment(seq, stamp, .)`
    {ns}/camera/{side}/info    camera info, put every `period_s` and answered as a queryable

Image publishers block rather than drop (a dropped image would be a frame the service
never answers). Payloads are passed as the caller's reusable bytearrays: `put` copies
them, so no `ndarray.tobytes()` copy sits on the image-to-command path.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import zenoh

from qpservo.camera import SIDES, PinholeCamera
from qpservo.messages import encode_camera_info, image_attachment
from qpservo.transport import JSON


class StereoImagePublisher:
    """`{ns}/camera/{left,right}/image` publishers."""

    def __init__(self, session: zenoh.Session, ns: str) -> None:
        block = zenoh.CongestionControl.BLOCK
        self._pubs = [session.declare_publisher(f"{ns}/camera/{s}/image", congestion_control=block) for s in SIDES]

    def put(self, seq: int, stamp_s: float, images: Sequence[np.ndarray],
            payloads: Sequence[bytes | bytearray]) -> None:
        """Publish frame `seq`: `payloads[i]` holds the bytes of `images[i]` (left, right)."""
        self.put_prepared(payloads, [image_attachment(seq, stamp_s, image) for image in images])

    def put_prepared(self, payloads: Sequence[bytes | bytearray], attachments: Sequence[bytes]) -> None:
        """Publish a pair whose attachments were made when it was captured (a delayed frame)."""
        for pub, payload, attachment in zip(self._pubs, payloads, attachments, strict=True):
            pub.put(payload, attachment=attachment)

    def close(self) -> None:
        for pub in self._pubs:
            pub.undeclare()


class CameraInfoPublisher:
    """`{ns}/camera/{left,right}/info`: put every `period_s` (`tick`) and answered on request."""

    def __init__(self, session: zenoh.Session, ns: str, cameras: Mapping[str, PinholeCamera],
                 period_s: float = 1.0) -> None:
        self.period_s = period_s
        self._info = {side: encode_camera_info(cameras[side]) for side in SIDES}
        self._keys = {side: f"{ns}/camera/{side}/info" for side in SIDES}
        self._pubs = {side: session.declare_publisher(key, encoding=JSON) for side, key in self._keys.items()}
        self._queryables = [session.declare_queryable(self._keys[side], self._answer(side)) for side in SIDES]
        self._next_mono_s = -np.inf

    def _answer(self, side: str) -> Callable[[zenoh.Query], None]:
        def callback(query: zenoh.Query) -> None:
            query.reply(self._keys[side], self._info[side], encoding=JSON)

        return callback

    def tick(self, mono_s: float) -> None:
        """Put both infos if `period_s` has passed since the last time (`mono_s`: monotonic [s])."""
        if mono_s < self._next_mono_s:
            return
        self._next_mono_s = mono_s + self.period_s
        for side, payload in self._info.items():
            self._pubs[side].put(payload)

    def close(self) -> None:
        entities: list[Any] = [*self._pubs.values(), *self._queryables]
        for entity in entities:
            entity.undeclare()
