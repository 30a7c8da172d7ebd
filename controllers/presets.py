"""Named law configurations shipped with the package (controllers/presets.toml).

A preset names a law, its source and a one-line description, and overrides some of the law's
parameters and of slip prevention's (controllers.slip.SlipParams); everything it does not name
keeps its default. `grasplab presets` lists them, `--preset NAME` selects one for a trial (then
`--param` overrides), and the live lab loads one through the API or the dashboard.

How the seed 000 gains are read (preset "seed000"). The paper prints k_p = 210,000,
k_d = 1,000, k_fi = 1,000 and k_fp = 50,000 without units.

- k_p and k_d multiply slider errors inside eq. 10's bracket, which is a slider force (the
  bracket times the pulley radii r is a joint torque). In SI they are 210,000 N/m and
  1,000 N s/m: 1 mm of error asks for 210 N, the order of the drive's own stiction (60 N) and
  force limit (120 N), and k_d / k_p = 4.8 ms puts the position loop's corner at 33 Hz, in
  line with "the fingers closed quickly, taking around 0.5 s to reach a steady position".
- k_fp and k_fi map the force error (eq. 8) onto the slider reference x_fs. Read in SI they
  would be 50 km of slider per newton. The scale of k_fp is set by the loop's physics: the
  tendon and the silicone cap give K = 3 N of fingertip force per mm of slider, so the
  proportional loop gain is k_fp K. One printed unit read as 1e-8 m/N gives k_fp = 5e-4 m/N
  and k_fp K = 1.5, a loop that settles without ringing behind the cap's 20 ms lag; read as
  1e-9 m/N (k_fp K = 0.15) the force loop would do nothing, and as 1e-7 m/N (k_fp K = 15) it
  oscillates against that lag.
- k_fi is then read one of two ways, and the reading is a calibration (experiment
  seed000-force-gains, run on the calibration targets only, never on Table 6 or 7):
  - per second: k_fi = 1,000 x 1e-8 = 1e-5 m/(N s), k_fi / k_fp = 0.02 1/s, an integral time
    of 50 s. Over a 10 s trial the loop is proportional: a hold at rest keeps whatever force
    x_ds squeezes, and after a lost contact (Fig. 10(b)) the thumb barely moves.
  - per 2 kHz sample: the paper's controller ran on data "acquired at a sampling frequency of
    2 kHz", and a discrete PI sums the error over samples, x_fs = k_fp e_k + k_fi sum_j e_j.
    In time units k_fi is then 1,000 x 1e-8 m/N x 2,000 1/s = 0.02 m/(N s), k_fi / k_fp =
    40 1/s (an integral time of 25 ms): a hold at rest reaches its references, and once the
    thumb and index lose the cup the force loop flexes the thumb to the end of its travel
    within a second, as Fig. 10(b) shows ("after the second perturbation the thumb is
    completely flexed").
  The preset takes the per-sample reading (SEED000_SAMPLE_HZ), with x_ds the planned
  positions themselves (no a-priori squeeze: the force loop closes the rest) and x_fs
  bounded by the slider's travel alone (eq. 8 bounds nothing).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from grasplab.controllers import CONTROLLERS
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamError, ParamValue, param_infos, replace_params
from grasplab.core.register import KINDS, Source, Uses, declare

# Printed units of the seed 000 force gains, m/N per unit (see the module docstring).
SEED000_FORCE_GAIN_UNIT = 1e-8
# The rate at which seed 000's force integral sums its error: the 2 kHz of its acquisition.
SEED000_SAMPLE_HZ = 2000.0


@dataclass(frozen=True)
class Preset:
    """One named configuration."""

    name: str
    law: str
    source: str
    description: str
    params: dict[str, ParamValue] = field(default_factory=dict)
    slip: dict[str, ParamValue] = field(default_factory=dict)
    sources: dict[str, Source] = field(default_factory=dict)  # by name; slip.NAME for slip's

    def law_params(self, params_type: type) -> Any:
        """The law's parameters: defaults with this preset's overrides."""
        return replace_params(params_type(), self.params, prefix=f"preset {self.name}: ")

    def slip_params(self) -> SlipParams:
        return replace_params(SlipParams(), self.slip, prefix=f"preset {self.name}: slip.")

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "law": self.law,
            "source": self.source,
            "description": self.description,
            "params": dict(self.params),
            "slip": dict(self.slip),
        }


def _source(preset: str, name: str, text: object) -> Source:
    """ "kind: text" from a preset's sources table as a register Source."""
    kind, _, why = str(text).partition(":")
    if kind.strip() not in KINDS:
        raise TypeError(
            f"preset {preset}: sources.{name} {text!r} does not start with one of "
            + ", ".join(f"'{k}:'" for k in KINDS)
        )
    return Source(kind.strip(), why.strip())


def load_presets(text: str) -> dict[str, Preset]:
    """Presets from TOML text (the shipped ones: presets.toml); each value they set must
    name its source.

    Raises:
        TypeError: a value without a source, or a source without a value.
    """
    out: dict[str, Preset] = {}
    for name, body in tomllib.loads(text).items():
        params, slip = dict(body.get("params", {})), dict(body.get("slip", {}))
        sources = {k: _source(name, k, v) for k, v in body.get("sources", {}).items()}
        values = list(params) + [f"slip.{k}" for k in slip]
        if missing := [k for k in values if k not in sources]:
            raise TypeError(f"preset {name}: no source for {', '.join(missing)} ([{name}.sources])")
        if extra := [k for k in sources if k not in values]:
            raise TypeError(
                f"preset {name}: sources for values it does not set: {', '.join(extra)}"
            )
        out[name] = Preset(
            name=name,
            law=str(body["law"]),
            source=str(body["source"]),
            description=str(body["description"]),
            params=params,
            slip=slip,
            sources=sources,
        )
    return out


def _declare(presets: dict[str, Preset]) -> None:
    """Each preset's values in the assumption register as preset.NAME.PARAM."""
    for p in presets.values():
        units = {i.name: i.unit for i in param_infos(CONTROLLERS[p.law].params_type)}
        slip_units = {f"slip.{i.name}": i.unit for i in param_infos(SlipParams)}
        values = dict(p.params) | {f"slip.{k}": v for k, v in p.slip.items()}
        for key, value in values.items():
            when = ("slip",) if key.startswith("slip.") else ()
            unit = (units | slip_units)[key]
            uses = Uses(presets=(p.name,), param=key, when=when)
            declare(f"preset.{p.name}.{key}", value, unit, p.sources[key], uses=uses)


PRESETS = load_presets(resources.files(__package__).joinpath("presets.toml").read_text())
_declare(PRESETS)


def get_preset(name: str) -> Preset:
    """The preset of that name, or ParamError listing the known ones."""
    if name not in PRESETS:
        raise ParamError(f"preset: unknown {name!r}; allowed: {', '.join(PRESETS)}")
    return PRESETS[name]
