"""The JSON shape of an old command's output, kept for its users: `experiment table3 --json`
(issue 11). It goes when the old command does."""

from __future__ import annotations

from typing import Any


def table3_rows(results: dict[str, Any]) -> list[dict[str, Any]]:
    """Seed000-table3's cells as `experiment table3 --json` printed them (issue 11): the
    object, the method (pd or cpg), the success rate in [0, 1] and the slider positions."""
    rows = []
    for c in results["cells"]:
        m, st = c["metrics"], c["settings"]
        paper = m["success_pct"]["paper"] or {}
        rows.append(
            {
                "object": st["object"],
                "method": "cpg" if "cpg" in st else "pd",
                "success_rate": (m["success_pct"]["mean"] or 0.0) / 100.0,
                "paper_success_rate": (paper.get("mean") or 0.0) / 100.0,
                "trials": c["trials"],
                "positions_mm": {
                    k: {"mean": m[f"{k}_mm"]["mean"], "sd": m[f"{k}_mm"]["sd"]}
                    for k in ("index", "middle", "thumb")
                },
                "outcomes": c["outcomes"],
            }
        )
    return rows
