"""The Steklov build reports its stages (a long silent run on DR_05 was the complaint)."""

from __future__ import annotations

import numpy as np

import alphacontours as ac
from alphacontours import _progress
from alphacontours.steklov import sketch_steklov


def test_sketch_steklov_shows_its_stages(monkeypatch, capsys) -> None:
    t = np.linspace(0, 2 * np.pi, 200)
    sk = ac.Sketch([np.stack([40 * np.cos(t), 25 * np.sin(t)], axis=1)])
    shape = ac.alpha_contours(sk)
    monkeypatch.setattr(_progress, "bars_enabled", lambda: True)
    sketch_steklov(shape, max_elements=300)
    err = capsys.readouterr().err
    for text in ("Steklov: regularizing", "Steklov: layer potentials", "Steklov: solving"):
        assert text in err, err
    monkeypatch.setattr(_progress, "bars_enabled", lambda: False)
    sketch_steklov(shape, max_elements=300)
    assert "Steklov" not in capsys.readouterr().err  # quiet when bars are off
