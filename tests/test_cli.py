"""The command line against its declarations: options generated from the specs allow what the
HTTP schema allows, and every option the README's synopses show exists in the parser."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.cli import build_parser
from grasplab.core.params import param_infos

README = Path(__file__).resolve().parent.parent / "README.md"


def _subparsers(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            return dict(a.choices)
    return {}


def _synopses() -> list[str]:
    """The README's command synopses: each `grasplab ...` in backticks that opens a list item."""
    text = README.read_text()
    return [m.group(1) for m in re.finditer(r"^- `(grasplab [^`]+)`", text, re.M)]


def test_every_option_in_the_readmes_synopses_is_the_parsers() -> None:
    synopses = _synopses()
    assert len(synopses) >= 10
    missing = []
    for line in synopses:
        parser: argparse.ArgumentParser = build_parser()
        path: list[str] = []
        for word in line.split()[1:]:
            sub = _subparsers(parser)
            if word not in sub:
                break
            parser, path = sub[word], [*path, word]
        known = {s for a in parser._actions for s in a.option_strings}
        for flag in re.findall(r"(--[a-z][a-z0-9-]*)", line):
            if flag not in known:
                missing.append(f"grasplab {' '.join(path)} {flag}")
    assert not missing, f"README shows options the parser lacks: {missing}"


def test_learn_cpgs_limits_are_the_learning_specs(capsys: pytest.CaptureFixture[str]) -> None:
    """The options come from the declarations POST /api/learning validates with: the same
    bounds, and the same message beyond them."""
    parser = build_parser()
    cmd = ["learn", "cpg", "--object", "cup", "--grasp", "tri", "--out", "x.json"]
    for info in param_infos(LearningSpec):
        if info.kind != "integer":
            continue
        flag = "--" + info.name.replace("_", "-")
        top = int(info.max)
        assert getattr(parser.parse_args([*cmd, flag, str(top)]), info.name) == top
        with pytest.raises(SystemExit):
            parser.parse_args([*cmd, flag, str(top + 1)])
        assert info.allowed in capsys.readouterr().err


def test_trial_options_are_the_trial_specs(capsys: pytest.CaptureFixture[str]) -> None:
    """Every declared field of a trial has its option, with the declared bounds and the
    declared message beyond them; what the command line builds validates as a TrialSpec."""
    parser = build_parser()
    infos = param_infos(TrialSpec)
    args = parser.parse_args(["trial"])
    assert set(args.declared) == {i.name for i in infos}
    for info in infos:
        flag = "--" + info.name.replace("_", "-")
        if info.kind in ("number", "integer"):
            top = int(info.max) if info.kind == "integer" else info.max
            assert getattr(parser.parse_args(["trial", flag, str(top)]), info.name) == top
            beyond = str(int(info.max) + 1 if info.kind == "integer" else info.max * 1.5 + 1)
            with pytest.raises(SystemExit):
                parser.parse_args(["trial", flag, beyond])
            assert info.allowed in capsys.readouterr().err
        elif info.kind == "choice":
            for value in info.choices:
                assert getattr(parser.parse_args(["trial", flag, value]), info.name) == value
    TrialSpec(**{i.name: getattr(args, i.name) for i in infos}).validate()
