"""Seed 001's random start grasps (sim.variability.start_draw, TrialSpec.start_grasp):
the same series of start poses for both laws, applied as drawn, the other sources kept."""

from __future__ import annotations

import math

import numpy as np
import pytest

from grasplab.app.batch.protocol import build_rig
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.spec import load
from grasplab.app.experiments.values import VALUES
from grasplab.core.signals import THUMB_AA
from grasplab.sim.variability import StartDraw


def test_table1s_two_laws_start_from_the_same_series_of_poses() -> None:
    """Seed 001: "the same series of hand starting poses was used for both methods"; each
    trial of an object a different pose."""
    exp = load("seed001-table1")
    poses: dict[tuple[int, int], list[object]] = {}
    for job in exp.jobs():
        assert isinstance(job.spec, TrialSpec) and job.spec.start_grasp == "random"
        poses.setdefault((job.column, job.repetition), []).append(job.spec.start_pose())
    assert all(len(p) == 2 and p[0] == p[1] for p in poses.values())
    per_object = [poses[(0, k)][0] for k in range(len(exp.seeds))]
    assert len(set(per_object)) == len(per_object)


def test_a_random_start_turns_the_thumb_and_shifts_the_object_by_its_draw() -> None:
    planned = TrialSpec(object="tennis-ball", controller="threshold", seed=4, pushes=0)
    random = TrialSpec(**{**planned.__dict__, "start_grasp": "random"})
    pose = random.start_pose()
    assert abs(pose.thumb_aa_rad) <= math.radians(random.start_thumb_aa_deg)
    assert abs(pose.offset_m[0]) <= 1e-3 * random.start_along_mm and pose.offset_m[1] == 0.0
    assert abs(pose.offset_m[2]) <= 1e-3 * random.start_across_mm
    assert pose.thumb_aa_rad != 0.0 and pose.offset_m[0] != 0.0 and pose.offset_m[2] != 0.0
    (rig0, var0, _), (rig1, var1, _) = build_rig(planned), build_rig(random)
    lo, hi = rig1.world.drive_range()
    turned = min(max(rig0.x_ds[THUMB_AA] + pose.thumb_aa_rad, lo[THUMB_AA]), hi[THUMB_AA])
    assert rig1.x_ds[THUMB_AA] == pytest.approx(turned)
    assert np.array_equal(np.delete(rig1.x_ds, THUMB_AA), np.delete(rig0.x_ds, THUMB_AA))
    p0 = rig0.world.data.xpos[rig0.world.object_body_id]
    p1 = rig1.world.data.xpos[rig1.world.object_body_id]
    # The scene's MJCF writes positions to 6 significant digits (0.1 um here).
    assert p1 - p0 == pytest.approx(np.array(pose.offset_m), abs=1e-6)
    # Its own stream: every other source draws what the planned trial drew.
    assert var1 == var0


def test_a_fall_before_the_first_perturbation_counts_as_a_fall_at_rest() -> None:
    spec = {"push_onset_s": 3.0}
    value = VALUES["failed_at_rest"].of_result
    assert value is not None
    assert value({"spec": spec, "failed_s": None, "release_s": 1.2}) == 0.0
    assert value({"spec": spec, "failed_s": 2.5, "release_s": 1.0}) == 1.0
    # Protocol times shift with the release: the shake began at 3.5 s.
    assert value({"spec": spec, "failed_s": 3.2, "release_s": 1.5}) == 1.0
    assert value({"spec": spec, "failed_s": 3.6, "release_s": 1.5}) == 0.0
    assert math.isnan(value({"outcome": "error"}))


def test_a_start_grasp_not_known_is_refused_by_name() -> None:
    from grasplab.core.params import ParamError

    with pytest.raises(ParamError, match="start_grasp: unknown 'wild'; allowed: planned, random"):
        TrialSpec(start_grasp="wild").validate()


def test_the_pose_models_demonstrations_can_start_from_random_grasps() -> None:
    """Seed 001 trained its GMM on grasps "each starting from a different hand pose": a
    [[learn]] poses run takes start_grasp (checked by name), and a demonstration from a
    random start draws it from seeds no test trial of Table I uses."""
    from grasplab.app.batch.pose_learning import DEMO_SEED_OFFSET, demo_spec
    from grasplab.app.experiments.cells import PosesSpec
    from grasplab.app.experiments.spec import parse
    from grasplab.core.params import ParamError

    exp = load("seed001-table1")
    assert [p.spec for p in exp.learn] == [PosesSpec(6, "random")]
    base = {"name": "x", "rows": [{"label": "r"}], "metrics": [{"name": "h", "of": "held"}]}
    bad = {**base, "learn": [{"name": "p", "what": "poses", "start_grasp": "wild"}]}
    with pytest.raises(ParamError, match="start_grasp: unknown 'wild'; allowed: planned, random"):
        parse(bad, "x")
    tests = {job.spec.start_pose() for job in exp.jobs() if isinstance(job.spec, TrialSpec)}
    for seed in range(6):
        spec = demo_spec("cup", seed, 0.0, 1.6, "random")
        assert spec.start_grasp == "random" and spec.seed == seed + DEMO_SEED_OFFSET
        assert spec.start_pose() not in tests
    planned = demo_spec("cup", 3, 0.0, 1.6, "planned")
    assert planned.seed == 3 and planned.start_pose() == StartDraw()


def test_a_law_at_the_icubs_tactile_rate_reads_its_fingertips_every_40_ticks() -> None:
    """Seed 001: "the tactile data were sampled at 50 Hz" (the seed001 presets' tactile
    rate): the law's readings change only every 40th 2 kHz tick and are held between; at
    the default rate they change from tick to tick."""
    from grasplab.controllers.presets import get_preset

    assert get_preset("seed001").params["tactile_rate_hz"] == 50.0
    assert get_preset("seed001-baseline").params["tactile_rate_hz"] == 50.0
    changed: dict[float, set[int]] = {}
    for rate in (50.0, 0.0):
        spec = TrialSpec(
            object="tennis-ball", controller="threshold", pushes=0, seed=1,
            controller_params={"tactile_rate_hz": rate},
        )  # fmt: skip
        rig, _, _ = build_rig(spec)
        last = rig.obs.force_n.copy()
        changed[rate] = set()
        for tick in range(1200):
            rig.tick()
            if not np.array_equal(rig.obs.force_n, last):
                changed[rate].add(tick)
            last = rig.obs.force_n.copy()
    assert changed[50.0] and all(t % 40 == 0 for t in changed[50.0])
    assert any(t % 40 != 0 for t in changed[0.0])
