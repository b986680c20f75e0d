import os
import pathlib
import shutil
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def cli(repo):
    """The caustic CLI binary (CAUSTIC_CLI, else target/release/caustic, built if missing)."""
    path = os.environ.get("CAUSTIC_CLI") or str(repo / "target" / "release" / "caustic")
    if not os.path.exists(path):
        cargo = shutil.which("cargo")
        if cargo is None:
            pytest.fail(f"the CLI binary {path} is missing and cargo is not on PATH to build it")
        subprocess.run([cargo, "build", "--release", "-p", "caustic-cli"], cwd=repo, check=True)
    return path


def require_ray():
    """Imports ray; a missing ray is a failure when CAUSTIC_REQUIRE_RAY=1 (CI), else a skip."""
    try:
        import ray  # noqa: F401
    except ImportError:
        if os.environ.get("CAUSTIC_REQUIRE_RAY") == "1":
            pytest.fail("ray is not installed but CAUSTIC_REQUIRE_RAY=1")
        pytest.skip("ray is not installed")
    return ray
