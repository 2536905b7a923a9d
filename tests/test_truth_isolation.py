"""The controller never reads the simulator's ground truth nor its perturbation.

Static: no code string in the controller package (`qpservo/`, docstrings and comments
aside) names `truth` or `perturb`, except the wire encoder the sim calls
(`messages.encode_truth`); and no module of it imports the sim. Dynamic: a running
`qpservo serve` has no subscriber that a `sim/truth` publisher matches (Zenoh's matching
status, through the router), while a subscriber declared for the purpose does match, so
the check can fail.
"""

from __future__ import annotations

import ast
import time
from pathlib import Path

import zenoh

from qpservo.security.roles import ROLES
from qpservo.transport import make_config
from qpservo_clients.launch import Stack

PACKAGE = Path(__file__).resolve().parents[1] / "qpservo"
FORBIDDEN = ("truth", "perturb")
ALLOWED_FUNCTIONS = {("messages.py", "encode_truth")}
"""The sim's `sim/truth` encoder lives with the other wire schemas."""
ALLOWED_STRINGS = {("roles.py", "sim/truth")}
"""The access control list names the key to grant it to the sim and eval roles only
(`test_only_the_sim_and_eval_roles_have_rights_on_the_truth`)."""


def _docstrings(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                ids.add(id(body[0].value))
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):  # attribute docstrings
            ids.add(id(node.value))
    return ids


def _offending_strings(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    skip = _docstrings(tree)
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and (path.name, node.name) in ALLOWED_FUNCTIONS:
            skip |= {id(n) for n in ast.walk(node)}
    return [f"{path.name}:{node.lineno}: {node.value!r}" for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip
            and (path.name, node.value) not in ALLOWED_STRINGS
            and any(word in node.value.lower() for word in FORBIDDEN)]


def test_no_controller_code_names_the_truth_or_the_perturbation() -> None:
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 30  # the package was found
    offending = [line for f in files for line in _offending_strings(f)]
    assert offending == []


def test_only_the_sim_and_eval_roles_have_rights_on_the_truth() -> None:
    granted = {role.name for role in ROLES.values()
               if any("truth" in key for keys in (role.put, role.subscribe, role.get, role.serve) for key in keys)}
    assert granted == {"sim", "eval"}


def test_the_static_check_sees_a_subscription_to_the_truth(tmp_path: Path) -> None:
    """What the check above would catch: a key expression built for `sim/truth`."""
    bad = tmp_path / "node.py"
    bad.write_text('"""Doc: sim/truth is fine here."""\nKEY = f"{ns}/sim/truth"\n')
    assert len(_offending_strings(bad)) == 1


def test_no_controller_module_imports_the_sim() -> None:
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.startswith(("qpservo_sim", "qpservo_clients")) for n in names), (path, names)


def _matching(publisher: zenoh.Publisher, want: bool, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if publisher.matching_status.matching == want:
            return want
        time.sleep(0.05)
    return bool(publisher.matching_status.matching)


def test_the_running_service_has_no_subscriber_on_the_truth(tmp_path: Path) -> None:
    with Stack(log_dir=tmp_path) as stack:
        stack.start("serve", ["serve", "--robot", "panda"])
        session = zenoh.open(make_config("client", connect=[stack.endpoint]))
        try:
            images = session.declare_publisher("qpservo/panda/camera/left/image")  # the service is up ...
            truth = session.declare_publisher("qpservo/panda/sim/truth")
            assert _matching(images, True, 30.0), "the service's image subscriber is not seen"
            stack.check_alive()
            assert not _matching(truth, False, 2.0), "something subscribes to qpservo/panda/sim/truth"
            # ... and the check can fail: a subscriber on the truth is seen the same way
            other = zenoh.open(make_config("client", connect=[stack.endpoint]))
            sub = other.declare_subscriber("qpservo/panda/sim/truth", lambda _: None)
            assert _matching(truth, True, 10.0)
            sub.undeclare()
            other.close()
            for publisher in (images, truth):
                publisher.undeclare()
        finally:
            session.close()
