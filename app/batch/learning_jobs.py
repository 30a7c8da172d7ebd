"""Learning runs started from the live lab (app.batch.background): PIBB's rollouts in the
lab's worker processes."""

from __future__ import annotations

import time
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

from grasplab.app.batch.background import BackgroundJobs, Job
from grasplab.app.batch.learning import LearningRun, learn
from grasplab.app.batch.learningspec import LearningSpec
from grasplab.controllers.cpg import NAMES


def learn_spec(spec: LearningSpec, **how: Any) -> LearningRun:
    """app.batch.learning.learn for a spec; `how`: learn's keywords for where it runs."""
    return learn(
        spec.object,
        spec.grasp,
        init=spec.init,
        periods=spec.periods,
        rollouts=spec.rollouts,
        seed=spec.seed,
        variability=spec.variability,
        **how,
    )


@dataclass
class LearningJob(Job):
    spec: LearningSpec = field(default_factory=LearningSpec)
    costs: list[float] = field(default_factory=list)
    run: LearningRun | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "id": self.id,
            "status": self.status,
            "spec": dict(self.spec.__dict__),
            "submitted": self.submitted,
            "finished": self.finished,
            "periods_done": len(self.costs),
            "progress": len(self.costs) / self.spec.periods,
            "costs": list(self.costs),
        }
        if self.run is not None:
            d["best_cost"] = self.run.best_cost
            d["mean_cost"] = self.run.mean_cost
            d["params"] = dict(zip(NAMES, self.run.mu, strict=True))
        if self.error:
            d["error"] = self.error
        return d


class LearningJobs(BackgroundJobs[LearningJob]):
    """The lab's learning runs, one at a time, rollouts in the lab's worker pool."""

    kind = "learning job"

    def submit(self, spec: LearningSpec) -> LearningJob:
        spec.validate()
        return self.enqueue(LearningJob(self.next_id(), time.time(), spec=spec))

    def run_job(self, job: LearningJob, pool: Executor) -> None:
        def on_period(_: int, cost: float) -> None:
            job.costs.append(cost)

        job.run = learn_spec(job.spec, executor=pool, on_period=on_period, stop=job.cancel.is_set)
