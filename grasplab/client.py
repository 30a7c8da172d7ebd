"""A Python client for a running lab (`grasplab serve`): one method per resource of the HTTP
API, errors raised as LabError with the server's problem details, telemetry as numpy arrays.

    from grasplab.client import Lab

    with Lab("http://127.0.0.1:8000") as lab:
        lab.set_grip(grip_n=4.0)
        lab.perturb("push", distance_m=0.01, speed_mps=0.04)
        tel = lab.telemetry(since=lab.state()["time_s"] - 2.0)
        print(tel["force_thumb_n"].max())
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import httpx
import numpy as np

__all__ = ["Lab", "LabError", "Telemetry"]

Json = dict[str, Any]


class LabError(Exception):
    """A request the lab refused or could not serve: the HTTP status and the RFC 9457
    problem details (title, detail, and for a bad field its name and allowed values)."""

    def __init__(self, status: int, problem: Json) -> None:
        self.status = status
        self.problem = problem
        self.detail = str(problem.get("detail") or problem.get("title") or "")
        super().__init__(f"HTTP {status}: {self.detail}")


@dataclass(frozen=True)
class Telemetry:
    """Rows of the telemetry ring: time in the first column, one row per kept 2 kHz tick."""

    episode: int
    columns: tuple[str, ...]
    rows: np.ndarray  # shape (n, len(columns))

    def __getitem__(self, column: str) -> np.ndarray:
        """One column over time, by name (see `columns`)."""
        try:
            return self.rows[:, self.columns.index(column)]
        except ValueError:
            raise KeyError(f"{column!r}; columns: {', '.join(self.columns)}") from None

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def time_s(self) -> np.ndarray:
        return self["time_s"]


class Lab:
    """A connection to one lab.

    Args:
        base_url: where `grasplab serve` answers (its --port).
        token: the access token, if the lab was started with one (needed to change state).
        timeout: seconds per request.
    """

    def __init__(
        self, base_url: str = "http://127.0.0.1:8000", token: str | None = None, timeout: float = 30
    ) -> None:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self._http = httpx.Client(base_url=base_url, headers=headers, timeout=timeout)

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> Lab:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def request(self, method: str, path: str, **kw: Any) -> Any:
        """Any request (httpx keywords: json, params, content, headers): the decoded JSON
        answer, or the text of another content type; LabError for a 4xx or 5xx."""
        r = self._http.request(method, path, **kw)
        if r.status_code >= 400:
            try:
                problem = r.json()
            except ValueError:
                problem = {"title": r.reason_phrase, "detail": r.text}
            raise LabError(r.status_code, problem)
        if r.headers.get("content-type", "").startswith("application/json"):
            return r.json()
        return r.text

    # --- state ----------------------------------------------------------------------------

    def info(self) -> Json:
        """Version, ports, and what the lab offers."""
        return dict(self.request("GET", "/api/info"))

    def state(self) -> Json:
        """Time, settings, grasp outcome and quality, health (RTF, tick lag), last events."""
        return dict(self.request("GET", "/api/state"))

    # --- the law --------------------------------------------------------------------------

    def controller(self) -> Json:
        """The running law: name, preset, parameters with their spec, internal state."""
        return dict(self.request("GET", "/api/controller"))

    def set_controller(self, name: str) -> Json:
        """Switch the law; `switch` in the answer says whether it took over the grasp."""
        return dict(self.request("PUT", "/api/controller", json={"name": name}))

    def presets(self) -> list[Json]:
        return list(self.request("GET", "/api/presets"))

    def apply_preset(self, name: str) -> Json:
        return dict(self.request("PUT", "/api/controller/preset", json={"name": name}))

    def act(self, name: str) -> Json:
        """Trigger an action of the running law (the hybrid law's "release")."""
        return dict(self.request("POST", "/api/controller/actions", json={"name": name}))

    def params(self) -> Json:
        return dict(self.request("GET", "/api/controller/params"))

    def set_params(self, **values: Any) -> Json:
        """Change some of the running law's parameters, the others kept."""
        return dict(self.request("PATCH", "/api/controller/params", json=values))

    def replace_params(self, **values: Any) -> Json:
        """Set the running law's parameters: the ones given, the rest their defaults."""
        return dict(self.request("PUT", "/api/controller/params", json=values))

    # --- grip, slip prevention, scene -----------------------------------------------------

    def grip(self) -> Json:
        """The desired fingertip forces (thumb_n, index_n, middle_n) and whether custom."""
        return dict(self.request("GET", "/api/grip"))

    def set_grip(
        self,
        grip_n: float | None = None,
        *,
        thumb_n: float | None = None,
        index_n: float | None = None,
        middle_n: float | None = None,
        default: bool = False,
    ) -> Json:
        """A grip strength (the thumb's force; the opposing fingers share it), some fingers'
        own forces, or back to the object's default."""
        body: Json = {"default": default} if default else {}
        for k, v in (("grip_n", grip_n), ("thumb_n", thumb_n), ("index_n", index_n)):
            if v is not None:
                body[k] = v
        if middle_n is not None:
            body["middle_n"] = middle_n
        return dict(self.request("PUT", "/api/grip", json=body))

    def slip(self) -> Json:
        return dict(self.request("GET", "/api/slip"))

    def set_slip(self, enabled: bool) -> Json:
        return dict(self.request("PUT", "/api/slip", json={"enabled": enabled}))

    def set_slip_params(self, **values: Any) -> Json:
        return dict(self.request("PATCH", "/api/slip/params", json=values))

    def scene(self) -> Json:
        return dict(self.request("GET", "/api/scene"))

    def set_scene(self, object: str, grasp: str) -> Json:
        """Another object or grasp: a new episode with the hand open."""
        return dict(self.request("PUT", "/api/scene", json={"object": object, "grasp": grasp}))

    def references(self) -> Json:
        """Where x_ds comes from (planner, cpg, object) and what can be chosen."""
        return dict(self.request("GET", "/api/references"))

    def set_references(self, source: str, **choice: Any) -> Json:
        """set_references("planner"), ("cpg", preset="cup-tri"), ("job", job=3) (a finished
        learning job's CPG) or ("object", object="cup"): the grasp starts again."""
        return dict(self.request("PUT", "/api/references", json={"source": source, **choice}))

    def start_learning(self, **spec: Any) -> Json:
        """Learn seed 000's CPG for an object and grasp (object, grasp, init, periods,
        rollouts, seed) in the lab's workers."""
        return dict(self.request("POST", "/api/learning", json=spec))

    def learning(self, job_id: int) -> Json:
        return dict(self.request("GET", f"/api/learning/{int(job_id)}"))

    def wait_learning(self, job_id: int, timeout: float = 600.0, poll_s: float = 0.5) -> Json:
        return _wait_job(lambda: self.learning(job_id), f"learning job {job_id}", timeout, poll_s)

    # --- experiments ------------------------------------------------------------------------

    def experiment_catalogue(self) -> list[Json]:
        """The papers' experiments shipped with the lab."""
        return list(self.request("GET", "/api/experiment-catalogue"))

    def start_experiment(self, name: str | None = None, spec: dict[str, Any] | None = None) -> Json:
        """Run a shipped experiment by name, or an experiment's tables (spec) in the lab's
        workers."""
        body = {"name": name} if spec is None else {"spec": spec}
        return dict(self.request("POST", "/api/experiments", json=body))

    def experiments(self) -> list[Json]:
        return list(self.request("GET", "/api/experiments"))

    def experiment(self, job_id: int) -> Json:
        """Progress; when done, its results and its report's URL."""
        return dict(self.request("GET", f"/api/experiments/{int(job_id)}"))

    def wait_experiment(self, job_id: int, timeout: float = 3600.0, poll_s: float = 1.0) -> Json:
        return _wait_job(lambda: self.experiment(job_id), f"experiment {job_id}", timeout, poll_s)

    def cancel_experiment(self, job_id: int) -> Json:
        """Stop it after the trials under way."""
        return dict(self.request("DELETE", f"/api/experiments/{int(job_id)}"))

    def experiment_report(self, job_id: int) -> str:
        """The finished experiment's report page (HTML)."""
        return str(self.request("GET", f"/api/experiments/{int(job_id)}/report"))

    def compare(self, trial: dict[str, Any], b: dict[str, Any]) -> Json:
        """Run the trial (A: its own configuration, as `run_trial` takes it) and again in
        B's configuration (`controller`, `preset`, `controller_params`, `slip_params`,
        `slip`) from the same seeded start, in the lab's workers."""
        return dict(self.request("POST", "/api/comparisons", json={"trial": trial, "b": b}))

    def comparisons(self) -> list[Json]:
        return list(self.request("GET", "/api/comparisons"))

    def comparison(self, job_id: int) -> Json:
        """Its status; when done, both runs' slip metrics and traces and B - A."""
        return dict(self.request("GET", f"/api/comparisons/{int(job_id)}"))

    def wait_comparison(self, job_id: int, timeout: float = 600.0, poll_s: float = 0.5) -> Json:
        return _wait_job(lambda: self.comparison(job_id), f"comparison {job_id}", timeout, poll_s)

    def comparison_poses(self, job_id: int) -> Json:
        """The finished comparison's body poses, A's and B's, from the same start (what
        the 3D view's ghost replays): `bodies`, `hz`, and per side `time_s`, `pos_m`,
        `quat` (w x y z)."""
        return dict(self.request("GET", f"/api/comparisons/{int(job_id)}/poses"))

    def comparison_report(self, job_id: int) -> str:
        """The finished comparison's report page (HTML)."""
        return str(self.request("GET", f"/api/comparisons/{int(job_id)}/report"))

    # --- perturbations and the run --------------------------------------------------------

    def perturb(self, kind: str, **spec: Any) -> Json:
        """A push, shake or impulse from now (or after delay_s); fields as in GET
        /openapi.json (PushIn, ShakeIn, ImpulseIn)."""
        return dict(self.request("POST", "/api/perturbations", json={"kind": kind, **spec}))

    def perturbations(self) -> list[Json]:
        return list(self.request("GET", "/api/perturbations"))

    def run(self) -> Json:
        return dict(self.request("GET", "/api/run"))

    def set_run(self, *, paused: bool | None = None, speed: float | None = None) -> Json:
        body = {k: v for k, v in (("paused", paused), ("speed", speed)) if v is not None}
        return dict(self.request("PATCH", "/api/run", json=body))

    def step(self, count: int = 1) -> Json:
        """Advance count ticks of 0.5 ms while paused."""
        return dict(self.request("POST", "/api/run/steps", json={"count": count}))

    def reset(self) -> Json:
        """Back to the open hand, settings kept: a new episode."""
        return dict(self.request("POST", "/api/run/resets"))

    def history(self, time_s: float | None = None) -> Json:
        """The frames kept to scrub and fork from (ticks and times); with time_s, the body
        poses of the newest frame at or before it."""
        params = {} if time_s is None else {"time_s": time_s}
        return dict(self.request("GET", "/api/run/history", params=params))

    def fork(self, tick: int | None = None, time_s: float | None = None) -> Json:
        """Continue from a frame of the history (its tick, or the newest at or before
        time_s), its exact state restored: a new episode that the session replays."""
        body = {"tick": tick} if tick is not None else {"time_s": time_s}
        return dict(self.request("POST", "/api/run/forks", json=body))

    # --- data -----------------------------------------------------------------------------

    def telemetry(self, since: float = -1.0, every: int = 1, max_rows: int = 20000) -> Telemetry:
        """The telemetry ring (this episode's last 60 s) after a simulated time."""
        params = {"since": since, "every": every, "max_rows": max_rows}
        d = self.request("GET", "/api/telemetry", params=params)
        columns = tuple(d["columns"])
        rows = np.asarray(d["rows"], dtype=float).reshape(-1, len(columns))
        return Telemetry(int(d["episode"]), columns, rows)

    def contact_telemetry(self, since: float = -1.0) -> Telemetry:
        """The contact ring (this episode's last 60 s at the snapshot rate): per fingertip,
        its contacts' most friction-cone use beside the slip detector's output, then its
        pad's taxels (`taxel_{finger}_{k}_n`, N)."""
        d = self.request("GET", "/api/telemetry/contacts", params={"since": since})
        columns = tuple(d["columns"])
        rows = np.asarray(d["rows"], dtype=float).reshape(-1, len(columns))
        return Telemetry(int(d["episode"]), columns, rows)

    def recording(self) -> Json:
        return dict(self.request("GET", "/api/recording"))

    def set_recording(self, active: bool) -> Json:
        return dict(self.request("PUT", "/api/recording", json={"active": active}))

    def recording_csv(self) -> str:
        return str(self.request("GET", "/api/recording.csv"))

    def session(self) -> Json:
        """The session so far (seed, start settings, every applied command with its tick):
        `grasplab replay FILE` re-runs it."""
        return dict(self.request("GET", "/api/session"))

    def save_session(self, path: str | Path) -> Path:
        import json

        p = Path(path)
        p.write_text(json.dumps(self.session()))
        return p

    # --- headless trials in the lab's workers ---------------------------------------------

    def trials(self) -> list[Json]:
        return list(self.request("GET", "/api/trials"))

    def submit_trial(self, **spec: Any) -> Json:
        """Queue one headless trial (fields as TrialIn in /openapi.json); 429 when full."""
        return dict(self.request("POST", "/api/trials", json=spec))

    def trial(self, trial_id: int) -> Json:
        return dict(self.request("GET", f"/api/trials/{int(trial_id)}"))

    def wait_trial(self, trial_id: int, timeout: float = 300.0, poll_s: float = 0.25) -> Json:
        """The trial once it is done or failed; TimeoutError if it takes longer."""
        deadline = time.monotonic() + timeout
        while True:
            t = self.trial(trial_id)
            if t["status"] in ("done", "failed"):
                return t
            if time.monotonic() > deadline:
                raise TimeoutError(f"trial {trial_id} still {t['status']} after {timeout:g} s")
            time.sleep(poll_s)

    def run_trial(self, timeout: float = 300.0, **spec: Any) -> Json:
        """Submit a trial and wait for it."""
        return self.wait_trial(int(self.submit_trial(**spec)["id"]), timeout)


def _wait_job(get: Callable[[], Json], what: str, timeout: float, poll_s: float) -> Json:
    """Poll a background job until it is neither queued nor running."""
    deadline = time.monotonic() + timeout
    while True:
        job = get()
        if job["status"] not in ("queued", "running"):
            return job
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what} still {job['status']}")
        time.sleep(poll_s)
