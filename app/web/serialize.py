"""The live state as plain JSON-ready data (dicts, lists, floats): serialised directly, since
FastAPI's generic encoder walk costs more than the rest of a request."""

from __future__ import annotations

from typing import Any

from grasplab.app.live.records import HEALTH_WINDOW_S, Snapshot
from grasplab.app.rig import DRIVES, SENSED
from grasplab.core.params import param_infos


def fingertips(s: Snapshot) -> list[dict[str, Any]]:
    return [
        {
            "name": name,
            "force_n": s.force_n[k],
            "force_ref_n": s.force_ref_n[k],
            "true_normal_n": s.tip_normal_n[k],
            "true_tangential_n": s.tip_tangential_n[k],
            "contact": s.tip_contact[k],
            "slipping": s.tip_slipping[k],
            "cone_use": s.tip_cone_use[k],
            "slip_signal": s.slip_signal[k],
            "taxels_n": s.taxels_n[k].tolist(),
        }
        for k, name in enumerate(SENSED)
    ]


def run_state(s: Snapshot) -> str:
    """preparing (the clock not started: kernels compiling), paused or running."""
    return "preparing" if s.preparing else "paused" if s.paused else "running"


def state_dict(s: Snapshot) -> dict[str, Any]:
    st = s.settings
    return {
        "time_s": s.time_s,
        "episode": s.episode,
        "run": {"paused": s.paused, "speed": s.speed, "state": run_state(s)},
        "health": {
            "window_s": HEALTH_WINDOW_S,
            "rtf": s.rtf,
            "tick_lag_p99_ms": s.tick_lag_p99_ms,
            "tick_lag_max_ms": s.tick_lag_max_ms,
            "tick_lag_p99_2s_ms": s.tick_lag_p99_recent_ms,
            "dropped_ticks": s.dropped_ticks,
            "dropped_ticks_total": s.dropped_ticks_total,
            "ticks": s.ticks,
        },
        "grasp": {
            "outcome": s.outcome,
            "failure_reason": s.failure_reason,
            "released": s.released,
            "slip_events": s.slip_events,
            "object_slip_m": s.object_slip_m,
            "slip_integral_m": s.slip_integral_m,
            "quality": s.quality,
        },
        "fingertips": fingertips(s),
        "contacts": s.contacts.rows(),
        "drives": [
            {"name": n, "pos": s.drive_pos[i], "target": s.drive_target[i]}
            for i, n in enumerate(DRIVES)
        ],
        "probe_travel_m": s.probe_travel_m,
        "object_pos_m": list(s.object_pos_m),
        "settings": {
            "version": st.version,
            "controller": st.controller,
            "preset": st.preset,
            "params": st.params,
            "slip_enabled": st.slip_enabled,
            "slip_params": st.slip_params,
            "object": st.object,
            "grasp": st.grasp,
            "force_ref_n": list(st.force_ref_n),
            "references": st.references,
        },
        "events": [
            {"time_s": e.time_s, "wall_time": e.wall_time, "kind": e.kind, "message": e.message}
            | ({"slip": e.slip} if e.slip is not None else {})  # a slip event's figures
            for e in s.events
        ],
        "recording": {"active": s.recording, "rows": s.recorded_rows},
    }


def spec_list(cls: type) -> list[dict[str, Any]]:
    """Each parameter's spec: its kind, its caption (human label, paper symbol, unit), a
    number's unit and range, or a choice's names."""
    out: list[dict[str, Any]] = []
    for i in param_infos(cls):
        d: dict[str, Any] = {"name": i.name, "kind": i.kind, "title": i.title, "unit": i.unit}
        d |= {"default": i.default, "doc": i.doc}
        d |= {"choices": list(i.choices)} if i.choices else {"min": i.min, "max": i.max}
        out.append(d)
    return out


def pert_dict(rec: Any, status: str) -> dict[str, Any]:
    return {
        "id": rec.id,
        "kind": rec.kind,
        "onset_s": rec.onset_s,
        "end_s": rec.end_s,
        "episode": rec.episode,
        "status": status,
        "spec": rec.spec,
    }
