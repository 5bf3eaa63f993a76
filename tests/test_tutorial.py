"""docs/tutorial.ipynb runs from top to bottom (nbclient), and shows its pictures."""

from __future__ import annotations

import os
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "tutorial.ipynb"


def test_tutorial_notebook_runs(tmp_path: Path) -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    env_path = os.environ.get("PYTHONPATH")
    client = NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    if env_path:  # a checkout run with PYTHONPATH=python: the kernel inherits it
        os.environ["PYTHONPATH"] = env_path
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    svgs = [o for o in outputs if "image/svg+xml" in o.get("data", {})]
    pngs = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(svgs) >= 3 and len(pngs) >= 3  # sketch, shape, mesh; three plots
    assert (tmp_path / "tutorial_mesh.obj").read_text().startswith("# alphacontours mesh")
