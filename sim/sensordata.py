"""The scene's MuJoCo sensors, in the order the tick's kernels read sensordata (sim.tick's
layout), and the check that a built model has them there."""

from __future__ import annotations

from collections.abc import Mapping

import mujoco

from grasplab.core.signals import SENSED_NAMES
from grasplab.sim.hand import DRIVE_JOINTS, FINGER_NAMES
from grasplab.sim.scene import SceneError
from grasplab.sim.sensors import LINK_CONTACTS
from grasplab.sim.surfaces import SKIN_CONTACTS, Axis
from grasplab.sim.tick import sensor_layout


def sensors_xml(
    walls: Mapping[str, Axis] | None = None, force_sensor: str = "fsr", skin: bool = False
) -> str:
    """Ground truth for metrics, and drive states for the encoders; order matters to the
    tick (sim.tick's layout, check_sensor_layout)."""
    lines = []
    for n in DRIVE_JOINTS:
        lines.append(f'<jointpos joint="{n}"/>')
    for n in DRIVE_JOINTS:
        lines.append(f'<jointvel joint="{n}"/>')
    # Per sensed fingertip (thumb, index, middle): contact count, force in the contact frame
    # (normal, tangential 1, tangential 2), relative velocity in the contact frame.
    for f in SENSED_NAMES:
        lines.append(
            f'<contact geom1="{f}_pad" subtree2="object" data="found force linvel" '
            f'reduce="maxforce" num="1"/>'
        )
    for f in FINGER_NAMES:
        lines.append(f'<contact subtree1="{f}_prox" subtree2="object" data="found"/>')
    lines.append('<contact geom1="palm_geom" subtree2="object" data="found"/>')
    lines.append('<contact geom1="floor" subtree2="object" data="found"/>')
    lines.append('<framepos objtype="body" objname="object" reftype="body" refname="palm"/>')
    lines.append('<framequat objtype="body" objname="object"/>')
    # Per sensed pad, for its FSR: where the contact lies and its normal (the same contact as
    # above), where the FSR's centre is, the silicone cap's three slides.
    for f in SENSED_NAMES:
        lines.append(
            f'<contact geom1="{f}_pad" subtree2="object" data="pos normal" reduce="maxforce" '
            'num="1"/>'
        )
        lines.append(f'<framepos objtype="site" objname="{f}_fsr"/>')
        for j in ("n", "t1", "t2"):
            lines.append(f'<jointpos joint="{f}_cap_{j}"/>')
    # A giving wall's plates, how far each is pressed in (objects without one have none).
    for f in walls or ():
        lines.append(f'<jointpos joint="wall_{f}"/>')
    # Last, named: the finger-base force sensors of a "base-ft" scene (World finds them).
    for f in SENSED_NAMES if force_sensor == "base-ft" else ():
        lines.append(f'<force name="{f}_base_force" site="{f}_base"/>')
    # Or the per-link tactile sums of a "links" scene: each sensed finger's contacts with the
    # object, every phalanx and its pad, the strongest LINK_CONTACTS (force in contact frame).
    links = SKIN_CONTACTS if skin else LINK_CONTACTS
    for f in SENSED_NAMES if force_sensor == "links" else ():
        lines.append(
            f'<contact name="{f}_links" subtree1="{f}_prox" subtree2="object" data="force" '
            f'reduce="maxforce" num="{links}"/>'
        )
    # And a skin's: each sensed pad's contacts with the tiles, the pad's truth their sum.
    for f in SENSED_NAMES if skin else ():
        lines.append(
            f'<contact name="{f}_skin" geom1="{f}_pad" subtree2="object" data="force" '
            f'reduce="maxforce" num="{SKIN_CONTACTS}"/>'
        )
    return "\n    ".join(lines)


def check_sensor_layout(model: mujoco.MjModel, n_walls: int) -> None:
    """The model's fixed sensors where the tick's kernels read them (sim.tick.sensor_layout).

    Raises:
        SceneError: a sensor is out of place (the scene's XML and the layout disagree).
    """
    want = sensor_layout(n_walls)
    have = [int(a) for a in model.sensor_adr[: len(want)]]
    if have != want:
        at = next(i for i, (a, b) in enumerate(zip(have, want, strict=False)) if a != b)
        raise SceneError(
            f"sensordata layout: sensor {at} starts at {have[at]}, the tick reads it at "
            f"{want[at]} (sim.tick's layout and sim.sensordata.sensors_xml disagree)"
        )
