"""A snapshot of the live lab after a chunk of ticks: copies, safe to read from any thread."""

from __future__ import annotations

from grasplab.app.live.lab import LiveLab
from grasplab.app.live.readers import contact_reader, tactile_reader
from grasplab.app.live.records import Health, Snapshot
from grasplab.sim.tally import TRUE_SLIP_SPEED_MPS


def take_snapshot(
    lab: LiveLab,
    *,
    paused: bool,
    speed: float,
    health: Health,
    recording: bool,
    recorded_rows: int,
    quality: dict[str, object],
) -> Snapshot:
    """Copy what the API and the viewer show of the lab (on the engine thread)."""
    rig = lab.rig
    w, d, obs, cmd, truth = rig.world, rig.world.data, rig.obs, rig.cmd, rig.truth
    m = rig.recorder.m
    sites = w.tip_site_ids
    lag99, lagmax, lag_recent = health.lag_ms()
    with lab.lock:
        events = tuple(lab.events)
    contacts = contact_reader(w).read(d)  # reads MjData only: the trajectory is untouched
    return Snapshot(
        time_s=w.time_s,
        episode=lab.episode,
        paused=paused,
        speed=speed,
        rtf=0.0 if paused else health.rtf(),
        tick_lag_p99_ms=lag99,
        tick_lag_max_ms=lagmax,
        dropped_ticks=health.dropped(),
        ticks=health.ticks,
        body_pos=d.xpos.copy(),
        body_quat=d.xquat.copy(),
        tip_pos=d.site_xpos[sites].copy(),
        tip_normal=-d.site_xmat[sites][:, 2::3].copy(),
        tip_normal_n=truth.normal_n,
        tip_tangential_n=truth.tangential_n,
        tip_contact=truth.tip_contact,
        tip_slipping=tuple(v > TRUE_SLIP_SPEED_MPS for v in truth.slip_speed_mps),
        contacts=contacts,
        tip_cone_use=contacts.tip_cone_use(),
        slip_signal=tuple(bool(s) for s in obs.slip),
        slip_integral_m=rig.slip.e_s,
        force_n=tuple(obs.force_n.tolist()),
        force_ref_n=tuple(obs.force_ref_n.tolist()),
        drive_pos=tuple(obs.drive_pos.tolist()),
        drive_target=tuple(cmd.drive_target.tolist()),
        probe_travel_m=w.probe_travel_m,
        object_pos_m=tuple(d.xpos[w.object_body_id].tolist()),
        released=w.released,
        outcome=m.outcome,
        failure_reason=m.failure_reason,
        slip_events=m.slip_events,
        object_slip_m=m.slip_distance_m,
        settings=lab.settings,
        controller_state=rig.law_state(),
        events=events,
        recording=recording,
        recorded_rows=recorded_rows,
        quality=quality,
        model=w.model,
        object_body_id=w.object_body_id,
        dropped_ticks_total=health.dropped_total,
        preparing=health.preparing,
        tick_lag_p99_recent_ms=lag_recent,
        taxels_n=tactile_reader(w).read(d, contacts),
    )


def contact_row(snap: Snapshot) -> tuple[float, ...]:
    """The snapshot's row of the contact ring (app.live.telemetry.CONTACT_COLUMNS)."""
    slip = (float(x) for x in snap.slip_signal)
    return (snap.time_s, *snap.tip_cone_use, *slip, *snap.taxels_n.ravel().tolist())
