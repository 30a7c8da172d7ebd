"""What the lab computes once and keeps: one folder per version of the code, the old ones
pruned."""

from __future__ import annotations

import os
from pathlib import Path

from grasplab.core.jit import prune


def test_old_versions_caches_are_pruned_newest_kept(tmp_path: Path) -> None:
    for age, name in enumerate(("v4", "v3", "v2", "v1")):  # v4 the newest
        (tmp_path / name).mkdir()
        (tmp_path / name / "k.nbc").write_text("x")
        os.utime(tmp_path / name, (1e9 - age * 100, 1e9 - age * 100))
    removed = prune(tmp_path, keep=2)
    assert sorted(p.name for p in removed) == ["v1", "v2"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v3", "v4"]
