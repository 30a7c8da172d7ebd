"""One tick of slip prevention in one compiled call: the detector, then e_s."""

from __future__ import annotations

import numpy as np

from grasplab.controllers.slip.detector import SlipDetector, detect_slip
from grasplab.controllers.slip.layer import SlipLayer, slip_integral
from grasplab.core.jit import kernel
from grasplab.core.signals import N_SENSED, O_FORCE, O_SENSED_ACTIVE, O_SLIP, Observation


def slip_prevention(
    detector: SlipDetector,
    layer: SlipLayer,
    obs: Observation,
    detect: bool,
    enabled: bool,
    slip_input: str,
) -> float:
    """One tick of slip prevention in one compiled call: the detector on the observation's
    forces into obs.slip (if detect: the scene has let go of the object), then the layer's
    e_s into the law's input. Returns e_s."""
    return _slip_tick(
        detector._state,
        detector._p,
        layer._state,
        layer._p,
        obs.floats,
        obs.flags,
        detect,
        enabled,
        slip_input == "force",
    )


@kernel
def _slip_tick(
    det_state: np.ndarray,
    det_p: np.ndarray,
    layer_state: np.ndarray,
    layer_p: np.ndarray,
    obs_f: np.ndarray,
    obs_b: np.ndarray,
    detect: bool,
    enabled: bool,
    to_force: bool,
) -> float:
    if detect:
        force = obs_f[O_FORCE : O_FORCE + N_SENSED]
        active = obs_b[O_SENSED_ACTIVE : O_SENSED_ACTIVE + N_SENSED]
        detect_slip(det_state, det_p, force, active, obs_b[O_SLIP : O_SLIP + N_SENSED])
    dt = det_p[7]
    return slip_integral(layer_state, layer_p, obs_f, obs_b, enabled, to_force, dt)
