"""A headless trial's protocol, in one place for trials, the bench, learning rollouts and pose
learning: the rig built from a spec, the perturbations scheduled for the release, the trial's
length, and the tick loop (Trial)."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Sequence

import numpy as np

from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import RELEASE_S, DriveStep, ForceProfile, References, Rig
from grasplab.controllers import Controller, make_controller
from grasplab.core.params import ParamError
from grasplab.sim.hand import HandParams
from grasplab.sim.objects import Wall
from grasplab.sim.perturb import Perturbation, ProbeArm, WristShake
from grasplab.sim.scene import SceneConfig, SceneError
from grasplab.sim.sensors import BaseFtParams, FsrParams
from grasplab.sim.variability import Draw, draw, variability
from grasplab.sim.world import World


class Trial:
    """One headless trial: a rig, the perturbations of its protocol, its length, the loop.

    Protocol times (the perturbations' onsets, duration_s) are stated for a release at
    RELEASE_S and shift with the actual one (Rig.after_release, Rig.release_delay_s). With
    from_start, duration_s counts from the start whatever the release (a learning rollout's
    counters run for a fixed time).

    Args:
        rig: the rig, reset (its scene holding the object, or it resting on its support).
        duration_s: the trial's length.
        perturbations: scheduled at the release, shifted with it.
        from_start: duration_s from the start instead of from a release at RELEASE_S.
        draw: the variation the scene was built with (Trial.from_spec's), for results.
    """

    def __init__(
        self,
        rig: Rig,
        duration_s: float,
        perturbations: Sequence[Perturbation] = (),
        *,
        from_start: bool = False,
        draw: Draw | None = None,
    ) -> None:
        self.rig = rig
        self.duration_s = duration_s
        self.perturbations = list(perturbations)
        self.from_start = from_start
        self.draw = draw
        self.ticks_run = 0

    @classmethod
    def from_spec(cls, spec: TrialSpec) -> Trial:
        """The spec's trial: build_rig's rig and perturbations, trial_duration_s's length.

        Raises:
            ParamError: a bad field of the spec (nothing has run).
        """
        rig, var, pert = build_rig(spec)
        return cls(rig, trial_duration_s(spec, pert), pert, draw=var)

    @property
    def world(self) -> World:
        return self.rig.world

    @property
    def end_s(self) -> float:
        """Where the loop stops: duration_s, shifted by how much later than RELEASE_S the
        scene let go (before it has: by the most it can)."""
        if self.from_start:
            return self.duration_s
        return self.duration_s + self.rig.release_delay_s

    @property
    def max_ticks(self) -> int:
        """The most ticks the loop runs: the latest end (end_s while the scene has not let
        go) in ticks."""
        return round(self.end_s / self.rig.world.dt)

    def ticks(self) -> Iterator[int]:
        """Run the trial from the rig's reset state, yielding each tick's index once it has
        ticked (what the caller reads or records then is that tick's), up to end_s and at
        most max_ticks ticks. Once for a trial: it schedules the perturbations.

        Raises:
            DivergenceError: the simulation broke (ticks_run says how far it came).
        """
        rig, world = self.rig, self.rig.world
        start = world.truth()  # the reset scene: the open hand, the object where it starts
        rig.recorder.m.start_contact = any(start.finger_contact) or start.palm_contact
        rig.after_release(self.perturbations)
        n_max = self.max_ticks
        n = self.ticks_run = 0
        while n < n_max and world.time_s < self.end_s:
            rig.tick()
            yield n
            n = self.ticks_run = n + 1

    def run(self) -> Trial:
        """The whole trial, nothing read between ticks.

        Raises:
            DivergenceError: the simulation broke.
        """
        for _ in self.ticks():
            pass
        return self


def trial_duration_s(spec: TrialSpec, pert: list[Perturbation]) -> float:
    """The trial's length for a release at RELEASE_S: the spec's, else 2 s past the last
    perturbation's end and at least 5 s."""
    last_end = max((p.end_s for p in pert), default=RELEASE_S)
    return spec.duration_s or max(5.0, last_end + 2.0)


def attach_pose_model(controller: Controller, path: str) -> None:
    """Give a law that uses seed 001's stable-pose model (hierarchical) the model in path.

    Raises:
        ParamError: the law takes no pose model, or the file does not load.
    """
    from grasplab.controllers.posegmm import PoseModel

    if not controller.uses_pose_model:
        raise ParamError(f"pose-model: {controller.name} uses no pose model")
    try:
        controller.set_pose_model(PoseModel.load(path))
    except (OSError, ValueError, KeyError) as e:
        raise ParamError(f"pose-model: cannot load {path!r}: {e}") from None


def build_rig(spec: TrialSpec) -> tuple[Rig, Draw, list[Perturbation]]:
    """The trial's rig (scene with this seed's variation, law, slip prevention) and its
    protocol perturbations (not yet scheduled: see Rig.after_release).

    Raises:
        ParamError: a bad field of the spec.
    """
    spec.validate()
    controller = make_controller(spec.law, spec.law_params())
    if spec.pose_model is not None:
        attach_pose_model(controller, spec.pose_model)
    rng = np.random.default_rng(spec.seed)
    world, var = trial_world(spec, rng)
    try:
        references = spec.references()
    except SceneError as e:
        raise ParamError(str(e)) from None
    turn = spec.start_pose().thumb_aa_rad
    if turn:
        references = dataclasses.replace(references or References(), thumb_aa_offset_rad=turn)
    rig = Rig(
        world,
        controller,
        spec.detector_params(),
        spec.force_ref_n,
        spec.safety_factor,
        references=references,
    )
    rig.slip_enabled = spec.slip
    rig.reference_profile = spec.reference_profile
    rig.force_profile = ForceProfile(
        spec.force_profile,
        spec.force_profile_at_s,
        spec.force_step_scale,
        spec.force_sine_amplitude,
        spec.force_sine_period_s,
    )
    rig.drive_step = DriveStep(spec.drive_step_m, spec.drive_step_at_s)
    pert: list[Perturbation] = list(spec.pushes_list(rng))
    if spec.shake:
        pert.append(WristShake(spec.push_onset_s))
    return rig, var, pert


def trial_world(spec: TrialSpec, rng: np.random.Generator) -> tuple[World, Draw]:
    """The trial's scene with the variation drawn from rng (its first draws: the seed's
    generator, as build_rig passes it), and the draw.

    Raises:
        ParamError: a scene that cannot be built.
    """
    var = draw(variability(spec.variability), rng)
    start = spec.start_pose().offset_m
    offset = tuple(a + b + c for a, b, c in zip(var.offset_m, spec.offset_m, start, strict=True))
    try:
        cfg = SceneConfig(
            spec.object,
            spec.grasp,
            friction_scale=var.friction_scale * spec.friction_scale,
            offset_m=offset,  # type: ignore[arg-type]
            yaw_deg=var.yaw_deg,
            tilt_deg=var.tilt_deg,
            mass_scale=var.mass_scale,
            start=spec.start,
            probe=ProbeArm(
                stiffness_n_per_m=spec.probe_stiffness_n_per_m,
                force_limit_n=spec.probe_force_limit_n,
            ),
            hand=HandParams(cap_normal_n_per_m=spec.cap_stiffness_n_per_m),
            wall=Wall(spec.wall_stiffness_n_per_m, spec.crush_deflection_m),
            force_sensor=spec.force_sensor,
            soft_model=spec.soft_model,
        )
        fsr = FsrParams(
            offset_v=var.fsr_offset_v,
            drift_v_per_s=var.fsr_drift_v_per_s,
            load_spread_radius_m=spec.fsr_load_spread_m,
            reads=spec.fsr_reads,
        )
        ft = BaseFtParams(spec.ft_noise_n, spec.ft_bandwidth_hz, spec.ft_threshold_n)
        return World.build(cfg, fsr, seed=spec.seed, ft=ft), var
    except SceneError as e:
        raise ParamError(str(e)) from None
