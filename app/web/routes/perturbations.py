"""Perturbations: probe pushes (seed 000), wrist shakes (seed 001), force impulses."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from grasplab.app.web import models
from grasplab.app.web.routes.common import READ, WRITE, Lab
from grasplab.app.web.serialize import pert_dict


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["perturbations"])
    engine = lab.engine

    @r.get("/api/perturbations", responses=READ)
    def list_perturbations() -> list[dict[str, Any]]:
        return [pert_dict(rec, status) for rec, status in engine.perturbations()]

    @r.post("/api/perturbations", status_code=201, responses=WRITE)
    def post_perturbation(body: models.PerturbationIn) -> dict[str, Any]:
        """A probe push, a wrist shake or a force impulse, from now (or after delay_s); the
        fields are those of its kind."""
        spec = body.model_dump(exclude_unset=True)
        kind = spec.pop("kind")
        rec = engine.perturb(kind, **spec)
        return pert_dict(rec, rec.status(engine.snapshot().time_s, rec.episode))

    return r
