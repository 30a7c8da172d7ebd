"""The hand's kinematics fitted to seed 000 Table 3 (sim.kinematics, `grasplab calibrate`)."""

from __future__ import annotations

import pytest

from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.controllers.cpg import TABLE3_CPG_CUP_DESIRED_M, THETA_FULL, fit_theta_full
from grasplab.sim.hand import HandParams
from grasplab.sim.kinematics import TABLE3_STOPS_MM, fit_table3, touch_angles
from grasplab.sim.planner import plan_placed
from grasplab.sim.plans import plan_grasp

# The issue's bar for the calibrated hand: within 1.5 mm of Table 3's positions.
WITHIN_MM = 1.5


def test_the_fit_puts_every_stop_within_1_5_mm_of_table3() -> None:
    hand = HandParams()
    fit = fit_table3(hand)
    rows = {(o, f): (sim, paper) for o, f, sim, paper in fit.rows}
    assert set(rows) == {(o, f) for o, stops in TABLE3_STOPS_MM.items() for f in stops}
    for (o, f), (sim, paper) in rows.items():
        assert sim == pytest.approx(paper, abs=WITHIN_MM), (o, f)
    # The shipped hand is the fit (grasplab calibrate checks the slack against a PD hold).
    assert fit.pulley_r1_m(hand) == pytest.approx(hand.pulley_mcp_m, abs=1e-5)
    assert fit.thumb_pulley_scale == pytest.approx(hand.thumb_pulley_scale, abs=0.005)
    assert 0.0 < hand.tendon_slack_m < fit.offset_m


def test_the_pd_on_the_cups_positions_ends_where_table3s_did() -> None:
    """Seed 000 Table 3: the PD on the cup's predetermined positions reached 16.7 / 16.7 /
    9.4 mm (index, middle, thumb); the calibrated hand within 1.5 mm of each."""
    r = run_trial(
        TrialSpec(object="cup", grasp="tri", preset="seed000-pd", pushes=0, variability="none")
    )
    assert r.metrics.outcome == "held"
    stops = TABLE3_STOPS_MM["cup"]
    for d, f in ((0, "index"), (1, "middle"), (2, "thumb")):
        assert 1000 * r.drive_pos_m[d] == pytest.approx(stops[f], abs=WITHIN_MM), f


def test_the_cylinders_sit_where_the_cup_sat_so_the_cups_positions_miss_the_small_ones() -> None:
    """Table 3's PD on the cup's positions holds the 8 cm cylinder and misses the 3.4 and
    2 cm ones: placed where the cup sat, the small ones need every finger to curl further
    than the cup's touch, the large one less."""
    hand = HandParams()
    cup = plan_grasp("cup", "tri", hand)
    q = touch_angles(hand)
    assert q["cylinder80"]["index"] < q["cup"]["index"] < q["cylinder34"]["index"]
    assert q["cylinder80"]["thumb"] < q["cup"]["thumb"] < q["cylinder34"]["thumb"]
    assert q["cylinder34"]["thumb"] < q["cylinder20"]["thumb"]
    small = plan_placed("cylinder20", "tri", hand, cup)
    assert small.object_pos_palm_m == cup.object_pos_palm_m
    assert small.thumb_aa_rad == cup.thumb_aa_rad
    # Each pad touches (the planner refuses a proximal phalanx first).
    assert all(u > 0.0 for u in small.contact_u)


def test_the_theta_map_fitted_with_the_slack_puts_table5s_cup_set_near_table3() -> None:
    hand = HandParams()
    theta_full, rows = fit_theta_full(hand.tendon_slack_m, hand.slider_travel_m)
    assert theta_full == pytest.approx(THETA_FULL, abs=0.015)  # shipped as fitted
    assert [paper for _, _, paper in rows] == pytest.approx(
        [1000 * x for x in TABLE3_CPG_CUP_DESIRED_M]
    )
    for _, sim, paper in rows:
        assert sim == pytest.approx(paper, abs=WITHIN_MM)
