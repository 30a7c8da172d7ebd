"""Slip prevention for any law: detection on the FSR force signal, and the slip integral e_s.

Seed 000: "after preprocessing and rectification, a threshold mechanism has been adopted to
extract a binary slip signal". Here the preprocessing is a first-order high-pass (removes the
steady grip force) followed by a first-order low-pass (removes sensor noise); the rectified
band is compared with a threshold, and a detection is held for a minimum time so that one slip
event gives one clean pulse.

The binary signal is integrated into e_s (seed 000 eq. 10: "the slippage signal (the integral
signal) which acts as an additional error of the position inner control loop"), and SlipLayer
hands e_s to the running law where that law takes it (see SlipLayer).
"""

from grasplab.controllers.slip.detector import SlipDetector, detect_slip
from grasplab.controllers.slip.layer import INDEX_TIP, SlipLayer, slip_integral
from grasplab.controllers.slip.params import DETECTOR, SlipParams
from grasplab.controllers.slip.prevention import slip_prevention

__all__ = [
    "DETECTOR",
    "INDEX_TIP",
    "SlipDetector",
    "SlipLayer",
    "SlipParams",
    "detect_slip",
    "slip_integral",
    "slip_prevention",
]
