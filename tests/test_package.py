"""The lab as a user installs it: a built wheel in a fresh venv serves the same working lab."""

from __future__ import annotations

import subprocess
import sys
import time
import tomllib
from pathlib import Path

import httpx
import pytest

from tests.conftest import free_port

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_the_built_wheel_installs_and_serves_the_dashboard(tmp_path: Path) -> None:
    def run(*args: str) -> None:
        subprocess.run(args, check=True, capture_output=True, text=True, timeout=600)

    run(sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT))
    wheel = next(tmp_path.glob("grasplab-*.whl"))
    venv = tmp_path / "venv"
    run(sys.executable, "-m", "venv", str(venv))
    run(str(venv / "bin" / "pip"), "install", "-q", str(wheel))
    # Nothing of the checkout is importable from here: only the installed package serves.
    port, viser_port = free_port(), free_port()
    cmd = [str(venv / "bin" / "grasplab"), "serve", "--port", str(port)]
    cmd += ["--viser-port", str(viser_port)]
    log = (tmp_path / "serve.log").open("w")
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=log, stderr=subprocess.STDOUT)
    try:
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 90.0
        while True:
            assert proc.poll() is None, (tmp_path / "serve.log").read_text()
            try:
                page = httpx.get(url + "/", timeout=2.0)
                break
            except httpx.HTTPError:
                assert time.monotonic() < deadline, (tmp_path / "serve.log").read_text()
                time.sleep(0.5)
        assert page.status_code == 200 and "<title>grasplab" in page.text
        presets = httpx.get(url + "/api/presets", timeout=5.0).json()  # package data
        assert any(p["name"] == "seed000" for p in presets)
        info = httpx.get(url + "/openapi.json", timeout=5.0).json()["info"]
        version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
        assert info["version"] == version  # the package's own, not a second copy
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        log.close()


def test_every_package_folder_is_listed_for_the_build() -> None:
    """A sub-package missing from pyproject's list is missing from the wheel (the checkout
    used in place would never notice)."""
    root = ROOT
    listed = set(
        tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {"grasplab"}
    for top in ("app", "sim", "controllers", "core", "static"):
        for init in (root / top).rglob("__init__.py"):
            rel = init.parent.relative_to(root).parts
            found.add(".".join(("grasplab", *rel)))
    assert found == listed, {"missing": found - listed, "extra": listed - found}
