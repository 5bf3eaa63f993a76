"""The README is a guide that must stay true: its set-up commands, its Python tour (run
on the demo sketch) and its list of command-line subcommands."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from alphacontours.cli import build_parser
from alphacontours.demo import DEMO_SVG

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


def test_starts_with_the_two_set_up_commands():
    first = _blocks("bash")[0]
    assert README.index("```bash") < README.index("\n## ")
    assert first.splitlines() == [
        "pip install . && alphacontours demo",
        "pip install '.[test]' && pytest",
    ]


def test_python_tour_runs_on_the_demo_sketch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    shutil.copy(DEMO_SVG, tmp_path / "sketch.svg")
    monkeypatch.chdir(tmp_path)
    t = np.linspace(0, 2 * np.pi, 50)
    namespace = {"arr0": np.c_[np.cos(t), np.sin(t)], "arr1": np.c_[t, t]}
    code = "\n".join(_blocks("python"))
    assert "import alphacontours as ac" in code
    exec(compile(code, "README.md", "exec"), namespace)
    shape, res = namespace["shape"], namespace["res"]
    assert namespace["sk"].source == "sketch.svg" and namespace["drawn"].n_strokes == 2
    # the demo house: one piece, with the two windows, the attic window and the door as holes
    assert (len(shape.exteriors), len(shape.interiors)) == (1, 4)
    assert bool(shape.contains([[200.0, 250.0]])[0])  # the tour's heat source is inside
    assert len(res.strokes) == len(shape.strokes) and res.u.max() > 0
    assert (tmp_path / "shape.json").is_file() and (tmp_path / "heat.png").is_file()


def test_every_subcommand_has_an_example():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    section = README[README.index("## Command line") :]
    section = section[: section.index("\n## ", 1)]
    missing = [c for c in sub.choices if f"`alphacontours {c} " not in section]
    assert not missing, f"README 'Command line' has no example for: {missing}"
