"""The HTTP API's contract, checked by schemathesis against a real `grasplab serve`: every
response documented (status codes, bodies, headers, content types), every request the schema
allows accepted, and no server error; the engine still running at real time afterwards."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import start_server, stop_server

MAX_TIME_S = int(os.environ.get("GRASPLAB_CONTRACT_S", "60"))


@pytest.mark.slow
def test_schemathesis_finds_no_failure_against_a_real_server(tmp_path: Path) -> None:
    exe = shutil.which("schemathesis", path=str(Path(sys.executable).parent))
    assert exe, "schemathesis is a test extra: pip install -e '.[test]'"
    served = start_server()
    try:
        p = subprocess.run(
            [
                exe,  # schemathesis's default settings, no per-operation exceptions
                "run",
                f"{served.url}/openapi.json",
                "--checks",
                "all",
                "--max-time",
                str(MAX_TIME_S),
                "--seed",
                "1",
                # One worker: hypothesis describes its filter lambdas with ast.parse, and
                # CPython 3.11's AST constructor keeps its recursion depth in state shared
                # between threads (python/cpython gh-106905), so two worker threads can fail
                # the run with "SystemError: AST constructor recursion depth mismatch", as CI
                # did once: an error in the tool, not in the API.
                "--workers",
                "1",
                "--no-color",
            ],
            capture_output=True,
            text=True,
            timeout=MAX_TIME_S + 240,
            cwd=tmp_path,
        )
        summary = p.stdout[-6000:]
        assert p.returncode == 0, f"schemathesis found failures:\n{summary}\n{p.stderr[-2000:]}"
        with served.client() as c:  # whatever the run left, the engine still steps
            assert c.patch("/api/run", json={"paused": False, "speed": 1.0}).status_code == 200
            before = c.get("/api/state").json()["health"]
            time.sleep(2.0)
            after = c.get("/api/state").json()["health"]
        assert after["ticks"] > before["ticks"], "the engine stopped stepping"
        print(f"contract: engine afterwards at {after['rtf']:.2f} of real time, {after}")
    finally:
        log = stop_server(served)
    assert "Traceback" not in log, log[-4000:]
