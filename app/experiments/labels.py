"""How the reports write numbers and names: significant figures without exponents in the
range people read ("160 +- 220", not "160 +- 2.2e+02"), and recorded series as words with
units ("thumb force (N)", not force_thumb_n)."""

from __future__ import annotations

import math
import re

_FINGERS = ("thumb", "index", "middle", "ring", "little")


def sig(x: float, figures: int = 3) -> str:
    """x to `figures` significant figures, plain between 1e-4 and 1e6, else with an exponent."""
    if not math.isfinite(x):
        return str(x)
    if x == 0.0:
        return "0"
    if not 1e-4 <= abs(x) < 1e6:
        return f"{x:.{figures - 1}e}"
    exp = math.floor(math.log10(abs(x)))
    digits = figures - 1 - exp
    r = round(x, digits)
    if r != 0.0 and math.floor(math.log10(abs(r))) > exp:  # 9.99 -> 10.0: one digit fewer
        digits -= 1
        r = round(x, digits)
    return f"{r:.{max(digits, 0)}f}"


def mean_sd(mean: float, sd: float | None) -> str:
    """ "mean +- SD", the SD to two significant figures and the mean to the same decimal place
    (three significant figures at least)."""
    if sd is None or not math.isfinite(sd) or sd == 0.0 or mean == 0.0:
        return sig(mean) + ("" if sd is None else f" +- {sig(sd, 2)}")
    if not (1e-4 <= abs(mean) < 1e6 and 1e-4 <= sd < 1e6):
        return f"{sig(mean)} +- {sig(sd, 2)}"
    place = 1 - math.floor(math.log10(sd))  # decimals of the SD's second figure
    figures = max(3, math.floor(math.log10(abs(mean))) + 1 + place)
    return f"{sig(mean, figures)} +- {sig(sd, 2)}"


_UNITS = {"n": "N", "m": "m", "mm": "mm", "rad": "rad", "s": "s", "mps": "m/s", "v": "V"}
_WORDS = {
    "force": "force",
    "pos": "slider position",
    "ref": "reference",
    "aa": "A/A",
    "fe": "flexion",
    "fsr": "FSR",
}


def human(column: str) -> str:
    """A recorded series' name as words with its unit: force_thumb_n -> "thumb force (N)",
    force_ref_index_n -> "index force reference (N)", pos_thumb_fe -> "thumb flexion slider
    position (m)"; names it does not know come back as they are, underscores as spaces."""
    if column.startswith("law."):
        return f"law state {column[4:]}"
    parts = column.split("_")
    unit = ""
    if len(parts) > 1 and parts[-1] in _UNITS:
        unit = _UNITS[parts.pop()]
    fingers = [p for p in parts if p in _FINGERS]
    words = [_WORDS.get(p, p) for p in parts if p not in _FINGERS]
    if words and words[0] == "slider position" and not unit:
        unit = "m"
    if "A/A" in words:  # the thumb's abduction: an angle, not a slider
        words = ["A/A angle" if w == "A/A" else w for w in words if w != "slider position"]
        unit = "rad"
    if fingers == ["ring", "little"]:
        fingers = ["ring and little"]
    if "slider position" in words and "flexion" in words:
        words.remove("flexion")
        fingers = [f"{f} flexion" for f in fingers]
    text = " ".join([*fingers, *words])
    text = re.sub(r"\s+", " ", text).strip()
    return f"{text} ({unit})" if unit else text
