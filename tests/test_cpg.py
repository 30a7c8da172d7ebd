"""Seed 000's high level: the CPG (Figs. 2, 5), PIBB (eqs. 1-4), the contact counters and
cost (eqs. 2, 5, 6), against hand-worked numbers; and learning that lowers the cost."""

from __future__ import annotations

import math

import numpy as np
import pytest

from grasplab.app.batch import pibb
from grasplab.controllers.cpg import (
    CPG_PRESETS,
    NAMES,
    THETA_FULL,
    CpgParams,
    bounds,
    drive_references,
    load_cpg,
)
from grasplab.core.params import ParamError
from grasplab.sim.counters import ContactCounters


def test_pibb_softmax_weights_and_new_mean_by_hand() -> None:
    # Eq. 3 with lambda = 10 and costs 0, 10, 20: weights prop. to 1, e^-1, e^-2
    # = 1, 0.36788, 0.13534; their sum 1.50321 gives 0.66524, 0.24473, 0.09003.
    p = pibb.weights([0.0, 10.0, 20.0], 10.0)
    assert p == pytest.approx([0.66524, 0.24473, 0.09003], abs=1e-5)
    # Eq. 4: samples 0, 1, 2 -> 0.24473 + 2 * 0.09003 = 0.42479.
    mu = pibb.update(np.array([[0.0, 1.0], [1.0, 1.0], [2.0, 1.0]]), [0.0, 10.0, 20.0], 10.0)
    assert mu == pytest.approx([0.42479, 1.0], abs=1e-5)
    # The same costs shifted: the same weights (only differences matter).
    assert pibb.weights([100.0, 110.0, 120.0], 10.0) == pytest.approx(p)


def test_pibb_samples_around_the_mean_inside_the_box() -> None:
    lo, hi = bounds()
    mu = np.full(len(NAMES), 0.5)
    a = pibb.sample(mu, 8, np.random.default_rng([3, 0]), lo, hi)
    b = pibb.sample(mu, 8, np.random.default_rng([3, 0]), lo, hi)
    assert a.shape == (8, 15) and np.array_equal(a, b)  # seeded: reproducible
    assert bool(np.all(a >= lo)) and bool(np.all(a <= hi))
    # Eq. 1's sigma, a diagonal covariance of 0.1: a standard deviation of 0.316 in each
    # parameter's own unit (raw, as shipped), or of each box's width (normalised, scanned).
    assert (pibb.EXPLORATION_VARIANCE, pibb.EXPLORATION_SPACE) == (0.1, "raw")
    many = pibb.sample(mu, 4000, np.random.default_rng(1), lo - 10, hi + 10)
    assert many.std(axis=0) == pytest.approx(np.full(15, math.sqrt(0.1)), rel=0.05)
    centre = 0.5 * (lo + hi)
    rng = np.random.default_rng(1)
    wide = pibb.sample(centre, 4000, rng, lo, hi, variance=0.001, space="normalised")
    assert wide.std(axis=0) == pytest.approx(math.sqrt(0.001) * (hi - lo), rel=0.05)
    with pytest.raises(ValueError, match="allowed: raw, normalised"):
        pibb.sample(mu, 1, rng, lo, hi, space="box")


def test_cpg_output_for_table5_cup_by_hand() -> None:
    cup = CPG_PRESETS["cup-tri"].params
    assert (cup.f_hz, cup.phi13, cup.r3, cup.c3) == (0.01, 3.14, 0.3, 1.0)
    # At t = 10 s the centre and amplitude have settled (1 - 101 e^-100 = 1):
    # theta_1 = C1 + R1 cos(2 pi 0.01 10) = 2 + 0.18 cos(0.62832) = 2 + 0.18 * 0.80902
    # theta_3 = C3 + R3 cos(0.62832 + 3.14) = 1 - 0.3 * 0.80995.
    th = cup.theta(10.0)
    assert th[0] == pytest.approx(2.145623, abs=1e-5)
    assert th[2] == pytest.approx(0.757015, abs=1e-5)
    # From rest: at t = 0.1 s the response is 1 - (1 + 1) e^-1 = 0.26424 of the way.
    assert cup.theta(0.1)[0] == pytest.approx(
        0.26424 * (2 + 0.18 * math.cos(2 * math.pi * 0.001)), abs=1e-5
    )
    assert cup.theta(0.0) == [0.0] * 5  # the hand starts open
    # Mapped onto the drives: theta / theta_full of each range above its lo (a flexion
    # drive's is where its tendon is taut), clipped at its top.
    lo = np.array([0.005, 0.005, 0.005, -0.2, 0.005])
    hi = np.array([0.025, 0.025, 0.025, 1.0, 0.025])
    out = np.zeros(5)
    drive_references(cup, 10.0, lo, hi, out)
    assert out[2] == pytest.approx(0.005 + 0.020 * 0.757015 / THETA_FULL, abs=1e-8)
    # theta 0 holds a finger at lo (open, its tendon taut), and never below: the search box
    # (C <= 2, R <= 1) closes a finger at most 3 / theta_full of the way, past Table 3's 20.2 mm.
    high = CpgParams(c1=2.0, r1=1.0)  # theta_1 = 3 at t = 10 s (f = 0), theta_2 = 0
    drive_references(high, 10.0, lo, hi, out)
    assert out[1] == 0.005
    assert 0.0202 < out[0] <= 0.025


def test_cpg_files_and_presets_load_with_their_ranges_checked(tmp_path: object) -> None:
    from pathlib import Path

    d = Path(str(tmp_path))
    good = d / "run.json"
    good.write_text('{"params": {"f_hz": 0.05, "c1": 1.5}}')
    p = load_cpg(str(good))
    assert (p.f_hz, p.c1, p.r1) == (0.05, 1.5, 0.0)
    bad = d / "bad.json"
    bad.write_text('{"params": {"c1": 7}}')
    with pytest.raises(ParamError, match=r"cpg.c1: 7 is out of range; allowed \[0, 2\]"):
        load_cpg(str(bad))
    with pytest.raises(ParamError, match="neither a preset"):
        load_cpg("no-such-thing")
    assert CpgParams.from_vector(p.vector()) == p


def test_counters_and_cost_for_a_scripted_contact_sequence() -> None:
    # A bi-digital grasp (thumb, index), 10 ticks of 0.1 s:
    # 4 ticks nothing touches; 4 ticks both tips touch; 2 ticks the tips touch and the middle
    # finger (outside the grasp) touches too.
    c = ContactCounters(("thumb", "index"))
    none, both = (False,) * 3, (True, True, False)
    for _ in range(4):
        c.update(none, (False,) * 5, False, 0.1)
    for _ in range(4):
        c.update(both, (True, True, False, False, False), False, 0.1)
    for _ in range(2):
        c.update(both, (True, True, True, False, False), False, 0.1)
    # thumb, index: -0.4 + 0.6 = 0.2 each; middle: -0.2. J = 0.2; J_max = 2 * 1.0 = 2.
    assert c.counters[:3] == pytest.approx([0.2, 0.2, -0.2])
    assert (c.j, c.j_max, c.cost) == pytest.approx((0.2, 2.0, 1.8))
    # A finger of the grasp on the object with a phalanx but not its tip, and the palm, cost.
    d = ContactCounters(("thumb", "index"))
    d.update((True, False, False), (True, True, False, False, False), True, 0.1)
    # thumb +0.1 (tip) - 0.1 (palm); index -0.1 (no tip) - 0.1 (a phalanx instead).
    assert d.counters[:2] == pytest.approx([0.0, -0.2]) and d.cost == pytest.approx(0.4)
    # The ideal: both tips all along, nothing else: cost 0.
    e = ContactCounters(("thumb", "index"))
    for _ in range(5):
        e.update(both, (True, True, False, False, False), False, 0.1)
    assert e.cost == pytest.approx(0.0)


@pytest.mark.slow
def test_learning_lowers_the_cost_on_the_8cm_cylinder_within_10_periods(tmp_path: object) -> None:
    from pathlib import Path

    from grasplab.app.batch.learning import learn

    out = Path(str(tmp_path)) / "cyl.json"
    run = learn("cylinder80", "tri", periods=10, rollouts=8, seed=1, out=out)
    assert len(run.costs) == 10
    assert min(run.costs[-3:]) < run.costs[0]  # the cost went down
    assert run.best_cost < run.costs[0]
    # Resumable: the file holds the run; going on to 11 periods adds one.
    more = learn("cylinder80", "tri", periods=11, rollouts=8, seed=1, out=out, resume=True)
    assert more.costs[:10] == run.costs and len(more.costs) == 11


def test_a_rollout_is_a_function_of_its_parameters_alone() -> None:
    """Workers keep their world between rollouts; what ran before must not matter (the same
    seed gives the same learning run whatever the worker count)."""
    from grasplab.app.batch.learning import rollout_cost

    cup = tuple(CPG_PRESETS["cup-tri"].params.vector())
    other = tuple(CPG_PRESETS["egg-tri"].params.vector())
    first = rollout_cost("cup", "tri", cup, duration_s=0.6)
    rollout_cost("cup", "tri", other, duration_s=0.6)
    assert rollout_cost("cup", "tri", cup, duration_s=0.6) == first
    # Nothing touches with the hand left open: every expected fingertip counts down all along.
    zero = rollout_cost("cup", "tri", (0.0,) * 15, duration_s=0.6)
    assert zero == pytest.approx(2 * 3 * 0.6, abs=1e-6)


def test_rollouts_under_variability_each_grasp_their_own_drawn_scene() -> None:
    """Learning under the trials' variability (learning.variability "default"): each
    rollout's scene is drawn from its own seed, the same seed the same scene, another seed
    another placement of the cup and so another grasp."""
    from grasplab.app.batch.learning import _varied_seeds, rollout_cost

    cup = tuple(CPG_PRESETS["cup-tri"].params.vector())
    seeds = _varied_seeds(4, 0, 3, "default")
    assert _varied_seeds(4, 0, 3, "default") == seeds and len(set(seeds)) == 3
    assert _varied_seeds(4, 0, 3, "none") == [None] * 3
    planned = rollout_cost("cup", "tri", cup, duration_s=1.2)
    varied = [rollout_cost("cup", "tri", cup, duration_s=1.2, varied=v) for v in seeds]
    assert rollout_cost("cup", "tri", cup, duration_s=1.2, varied=seeds[0]) == varied[0]
    assert len({planned, *varied}) == 4


@pytest.mark.slow
def test_learn_cpg_command_same_result_whatever_the_workers(tmp_path: object) -> None:
    import json
    import subprocess
    import sys
    from pathlib import Path

    d = Path(str(tmp_path))
    outs = []
    for workers in ("1", "2"):
        p = subprocess.run(
            [
                sys.executable, "-m", "grasplab.app.cli", "learn", "cpg",
                "--object", "cylinder80", "--grasp", "tri", "--periods", "2",
                "--rollouts", "3", "--seed", "5", "--workers", workers,
                "--out", str(d / f"w{workers}.json"), "--json",
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )  # fmt: skip
        assert p.returncode == 0, p.stderr
        outs.append(json.loads(p.stdout))
    assert outs[0]["costs"] == outs[1]["costs"] and outs[0]["params"] == outs[1]["params"]
    assert len(outs[0]["costs"]) == 2 and set(outs[0]["params"]) == set(NAMES)
    assert outs[0]["best_cost"] <= max(outs[0]["costs"])


def test_learn_cpg_variability_choices_are_the_scenes_levels(capsys: pytest.CaptureFixture) -> None:
    """The command line lists its --variability choices without importing the simulation
    (for --help's speed): they must be sim.variability's levels, and another is refused by
    name with the allowed ones."""
    from grasplab.app.cli import build_parser
    from grasplab.sim.variability import LEVELS

    parser = build_parser()
    cmd = ["learn", "cpg", "--object", "cup", "--grasp", "tri", "--out", "x.json"]
    for level in LEVELS:
        assert parser.parse_args([*cmd, "--variability", level]).variability == level
    with pytest.raises(SystemExit):
        parser.parse_args([*cmd, "--variability", "wild"])
    err = capsys.readouterr().err
    assert "--variability" in err and all(repr(level) in err for level in LEVELS)
