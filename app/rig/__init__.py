"""One grasp being run: the world, its controller, the slip detector and the metrics, ticked.

The headless trial runner and the live engine both step a Rig, so a grasp behaves the same
in a script, in an experiment and in the browser. By job: the tick loop (loop), where the
slider references come from (references), the desired fingertip forces (forces).
"""

from grasplab.app.rig.forces import (
    DEFAULT_SAFETY,
    FORCE_PROFILES,
    GRAVITY,
    ForceProfile,
    default_force_refs,
    grip_refs,
)
from grasplab.app.rig.loop import (
    CLOSE_RAMP_S,
    COL,
    DRIVES,
    RELEASE_LATEST_S,
    RELEASE_S,
    SENSED,
    SERIES_COLUMNS,
    STEADY_BAND_N,
    STEADY_BAND_REL,
    STEADY_WINDOW_S,
    Rig,
    build_controller,
)
from grasplab.app.rig.references import (
    FOLD_LINE,
    FOLD_START_DEG,
    REFERENCE_PROFILES,
    RING_SQUEEZE_M,
    DriveStep,
    References,
    fold_line,
    fold_start_m,
    planned_x_ds,
    references_from,
)

__all__ = [
    "CLOSE_RAMP_S",
    "COL",
    "DEFAULT_SAFETY",
    "DRIVES",
    "FOLD_LINE",
    "FOLD_START_DEG",
    "FORCE_PROFILES",
    "GRAVITY",
    "REFERENCE_PROFILES",
    "RELEASE_LATEST_S",
    "RELEASE_S",
    "RING_SQUEEZE_M",
    "SENSED",
    "SERIES_COLUMNS",
    "STEADY_BAND_N",
    "STEADY_BAND_REL",
    "STEADY_WINDOW_S",
    "DriveStep",
    "ForceProfile",
    "References",
    "Rig",
    "build_controller",
    "default_force_refs",
    "fold_line",
    "fold_start_m",
    "grip_refs",
    "planned_x_ds",
    "references_from",
]
