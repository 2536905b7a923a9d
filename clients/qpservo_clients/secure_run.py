"""`--secure [DIR]` for the commands that start a whole stack (`qpservo demo`, `qpservo eval`,
`qpservo soak`).

With DIR, the run uses DIR's credentials (`qpservo secure init DIR`); without one, it
writes fresh credentials (valid for a day) into a temporary folder removed at the end.
Either way the folder reaches every `Stack` of the run through `QPSERVO_SECURE` (as it
would from the user's shell), so each process runs as its role over mutual TLS.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from qpservo.security.certificates import Validity
from qpservo.security.credentials import ENV_VARIABLE, SecureDir, secure_dir
from qpservo.security.init import write_credentials


def add_secure_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--secure", nargs="?", const="", default=os.environ.get(ENV_VARIABLE), metavar="DIR",
                        help="run every process over mutual TLS with per-role access control, with DIR's "
                             "credentials (`qpservo secure init DIR`; default $QPSERVO_SECURE) or, without DIR, "
                             "fresh ones in a temporary folder")


@contextlib.contextmanager
def secure_variable(value: str | None) -> Iterator[None]:
    """Within: `QPSERVO_SECURE` is `value` (None: unset); restored afterwards."""
    before = os.environ.get(ENV_VARIABLE)

    def assign(text: str | None) -> None:
        if text is None:
            os.environ.pop(ENV_VARIABLE, None)
        else:
            os.environ[ENV_VARIABLE] = text

    assign(value)
    try:
        yield
    finally:
        assign(before)


@contextlib.contextmanager
def secure_environment(value: str | None) -> Iterator[SecureDir | None]:
    """Within: `QPSERVO_SECURE` names the run's credentials (None: not secure, unchanged)."""
    if value is None:
        yield None
        return
    with contextlib.ExitStack() as stack:
        if value == "":
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="qpservo-secure-")))
            write_credentials(folder, [], Validity.days_from_now(1))
            value = str(folder)
        found = secure_dir(value)
        stack.enter_context(secure_variable(value))
        yield found
