"""The import-linter contracts hold, and each one fails when broken.

`lint-imports` (pyproject `[tool.importlinter]`) runs on the tree; then, per contract, on a
copy of the tree with one forbidden import added, where it must report that contract broken
(and only it, or the contracts downstream of it in `ALSO_BROKEN`).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")

VIOLATIONS = {
    "the controller and service never import the sim or the clients":
        ("qpservo/service/mission.py", "import qpservo_sim.world"),
    "the sim never imports the clients": ("sim/qpservo_sim/noise.py", "import qpservo_clients.client"),
    "the controller core is transport-free": ("qpservo/control/features.py", "import zenoh"),
    "the controller core never imports perception or the service":
        ("qpservo/control/shaping.py", "import qpservo.perception.image"),
    "the service core and the image pairing are transport-free": ("qpservo/service/pairing.py", "import zenoh"),
    "perception never imports the service": ("qpservo/perception/image.py", "import qpservo.service.pairing"),
}
ALSO_BROKEN = {
    "the controller core is transport-free": {"the service core and the image pairing are transport-free"},
}
"""Contracts a violation breaks too: the service core imports the controller core."""


def _lint(root: Path) -> subprocess.CompletedProcess[str]:
    paths = os.pathsep.join(str(root / p) for p in (".", "sim", "clients"))
    env = {**os.environ, "PYTHONPATH": paths}
    return subprocess.run([str(LINT_IMPORTS), "--no-cache"], cwd=root, env=env, capture_output=True, text=True,
                          timeout=120)


def test_the_tree_keeps_every_contract() -> None:
    done = _lint(REPO)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"{len(VIOLATIONS)} kept, 0 broken" in done.stdout


@pytest.fixture(scope="module")
def tree_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("tree")
    shutil.copy(REPO / "pyproject.toml", root)
    for folder in ("qpservo", "sim", "clients"):
        shutil.copytree(REPO / folder, root / folder, ignore=shutil.ignore_patterns("__pycache__", "*.xml", "web"))
    return root


@pytest.mark.parametrize("contract", sorted(VIOLATIONS))
def test_each_contract_fails_when_broken(tree_copy: Path, contract: str) -> None:
    file, line = VIOLATIONS[contract]
    target = tree_copy / file
    original = target.read_text()
    target.write_text(original + f"\n{line}  # injected by the test\n")
    try:
        done = _lint(tree_copy)
    finally:
        target.write_text(original)
    broken = {contract} | ALSO_BROKEN.get(contract, set())
    assert done.returncode != 0
    assert all(f"{c} BROKEN" in done.stdout for c in broken), done.stdout
    assert f"{len(VIOLATIONS) - len(broken)} kept, {len(broken)} broken" in done.stdout, done.stdout
