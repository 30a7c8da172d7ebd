"""Seed 000's high level in the lab: where x_ds comes from (the planner, a Table 5 CPG
preset, a finished learning job, another object's planned positions), and learning runs
(PIBB, off the engine thread) with their progress bar and cost chart."""

from __future__ import annotations

from typing import Any

import numpy as np

from grasplab.app.batch.learning_jobs import LearningJob, LearningJobs
from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.live.records import Settings
from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.inputs import Handle, coerce, param_input
from grasplab.controllers.cpg import CPG_PRESETS
from grasplab.core.params import ParamInfo, param_infos, params_dict
from grasplab.sim.objects import OBJECTS

PLANNER = "planner"
_RUN_SETTINGS = ("init", "periods", "rollouts", "variability")  # a learning run's own


def _choices(jobs: list[LearningJob]) -> tuple[str, ...]:
    done = [f"learned: job {j.id} ({j.spec.object} {j.spec.grasp})" for j in jobs if j.run]
    return (
        PLANNER,
        *(f"cpg {name}" for name in CPG_PRESETS),
        *done,
        *(f"{name}'s positions" for name in OBJECTS),
    )


class LearningSection:
    def __init__(self, ctx: PanelContext, st: Settings, learning: LearningJobs | None) -> None:
        self.ctx, self.learning = ctx, learning
        gui = ctx.gui
        self.menu: Any = ctx.control(
            gui.add_dropdown(
                "References",
                _choices(learning.list() if learning else []),
                initial_value=PLANNER,
                hint="where x_ds comes from; the grasp starts again",
            ),
            lambda v: self._use(str(v)),
        )
        self.inputs: dict[str, tuple[ParamInfo, Handle]] = {}
        self.bar: Any = None
        self.status: Any = None
        if learning is not None:
            # A run's own settings, as LearningSpec declares them (the scene gives the
            # object and the grasp; the seed stays the default, as the CLI's does).
            defaults = params_dict(LearningSpec())
            for info in param_infos(LearningSpec):
                if info.name in _RUN_SETTINGS:
                    handle = param_input(gui, info, defaults[info.name])
                    ctx.controls.append(handle)
                    self.inputs[info.name] = (info, handle)
            ctx.button("Learn the CPG for this scene", self._start, color="green")
            self.bar = gui.add_progress_bar(0.0, animated=False)
            self.status = gui.add_markdown("*no learning run yet*")
        self._job_id: int | None = None
        self.sync_settings(st)

    def _use(self, choice: str) -> object:
        e = self.ctx.engine
        if choice == PLANNER:
            return e.set_references("planner")
        if choice.startswith("cpg "):
            name = choice[4:]
            params = CPG_PRESETS[name].params.as_dict()
            return e.set_references("cpg", cpg=params, label=name)
        if choice.startswith("learned: job ") and self.learning is not None:
            job = self.learning.get(int(choice.split()[2]))
            params = job.to_dict().get("params", {})
            return e.set_references("cpg", cpg=params, label=f"job {job.id}")
        return e.set_references("object", object_name=choice.split("'s positions")[0])

    def _start(self) -> object:
        if self.learning is None:
            return None
        st = self.ctx.engine.snapshot().settings
        run = {name: coerce(info, h.value) for name, (info, h) in self.inputs.items()}
        spec = LearningSpec(object=st.object, grasp=st.grasp, **run)  # type: ignore[arg-type]
        job = self.learning.submit(spec)
        self._job_id = job.id
        return job

    def sync(self) -> np.ndarray | None:
        """Progress of this client's (or the latest) job; its cost curve for the chart."""
        if self.learning is None:
            return None
        jobs = self.learning.list()
        options = _choices(jobs)
        if tuple(self.menu.options) != options:
            value = self.menu.value
            self.menu.options = options
            if value in options:
                self.menu.value = value
        job = next((j for j in jobs if j.id == self._job_id), jobs[-1] if jobs else None)
        if job is None:
            return None
        self.bar.value = 100.0 * len(job.costs) / job.spec.periods
        last = f", cost {job.costs[-1]:.2f}" if job.costs else ""
        err = f" ({job.error})" if job.error else ""
        self.status.content = (
            f"**job {job.id}** {job.spec.object} {job.spec.grasp}: {job.status}{err}, "
            f"{len(job.costs)}/{job.spec.periods} periods{last}"
        )
        return np.array(job.costs, dtype=float)

    def sync_settings(self, st: Settings) -> None:
        """Show where the running references come from (the rig's source label)."""
        label, value = st.references, st.references
        if label.startswith("cpg job "):
            prefix = f"learned: job {label[8:]} "
            value = next((o for o in self.menu.options if o.startswith(prefix)), label)
        if value in self.menu.options:
            self.menu.value = value
