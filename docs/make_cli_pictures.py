"""Run every example of docs/cli.md and write its picture into docs/cli/.

::

    python docs/make_cli_pictures.py [--only NAME ...]

The examples run on the bundled demo sketch (``alphacontours/data/demo_sketch.svg``) and
on a deformed copy of it (for ``fmap``), through the real command line
(``python -m alphacontours.cli``), from the folder docs/cli/, so the commands printed in
cli.md are exactly the ones run here. Each command's stdout is written beside its picture
(``NAME.txt``). Pictures that the commands do not draw themselves (``mesh``: the .obj
file read back; ``batch``: the summary's shapes; ``info``: none) are drawn here with
matplotlib. Takes about 2 minutes (steklov and gallery are the slow ones).
"""

from __future__ import annotations

import argparse
import csv
import json
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

DOCS = Path(__file__).resolve().parent
OUT = DOCS / "cli"
DEMO = DOCS.parent / "python" / "alphacontours" / "data" / "demo_sketch.svg"

HANDLES = {
    "fixed": [[70.0, 360.0], [300.0, 360.0], [350.0, 360.0]],
    "handles": [{"from": [190.0, 125.0], "to": [235.0, 110.0]}],
    "radius": 12.0,
}

#: name -> the command line (run in docs/cli/, "demo.svg" is a copy of the demo sketch)
EXAMPLES: dict[str, str] = {
    "info": "alphacontours info demo.svg",
    "shape": "alphacontours shape demo.svg -o shape.png",
    "mesh": "alphacontours mesh demo.svg --quality 20 -o mesh.obj",
    "eigs": "alphacontours eigs demo.svg -k 6 -o eigs.png",
    "fiedler": "alphacontours eigs demo.svg --fiedler --on mesh -o fiedler.png",
    "steklov": "alphacontours steklov demo.svg -k 6 -o steklov.png",
    "heat": "alphacontours heat demo.svg --source 80,300 -o heat.png",
    "harmonic": (
        "alphacontours harmonic demo.svg --value 70,300,0 --value 300,300,1 "
        "--value 350,250,0.5 -o harmonic.png"
    ),
    "deform": "alphacontours deform demo.svg --handles handles.json -o deformed.json "
    "--png deform.png",
    "fmap": "alphacontours fmap demo.svg deformed.json -k 12 -o fmap.png",
    "gallery": "alphacontours gallery gallery demo.svg --figures 13,14",
    "batch": "alphacontours batch sketches -o batch --jobs 1",
    "demo": "alphacontours demo -o demo_out",
}


def run(name: str, command: str) -> str:
    argv = shlex.split(command)
    assert argv[0] == "alphacontours"
    r = subprocess.run(
        [sys.executable, "-m", "alphacontours.cli", *argv[1:]],
        cwd=OUT,
        capture_output=True,
        text=True,
    )
    ok = {0}
    if r.returncode not in ok:
        raise SystemExit(f"{command}: exit {r.returncode}\n{r.stderr}")
    (OUT / f"{name}.txt").write_text(f"$ {command}\n{r.stdout}", encoding="utf-8")
    print(f"$ {command}\n{r.stdout.rstrip()}")
    return r.stdout


def draw_mesh_obj(path: Path, png: Path) -> None:
    """The .obj as a mesh viewer shows it: y up, as stored (the file is upright)."""
    from matplotlib.figure import Figure

    lines = path.read_text().splitlines()
    v = np.array([[float(x) for x in ln.split()[1:3]] for ln in lines if ln.startswith("v ")])
    f = np.array([[int(x) - 1 for x in ln.split()[1:]] for ln in lines if ln.startswith("f ")])
    fig = Figure(figsize=(8, 5.6))
    ax = fig.add_subplot(1, 1, 1)
    ax.triplot(v[:, 0], v[:, 1], f, color="#1f78b4", linewidth=0.25)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(f"{path.name} as stored (y up): {len(v)} vertices, {len(f)} triangles")
    fig.savefig(png, dpi=110, facecolor="white", bbox_inches="tight")


def draw_batch(out_dir: Path, png: Path) -> None:
    """The shapes of the batch's JSON files, one panel each, with the summary's numbers."""
    from matplotlib.figure import Figure

    from alphacontours import SketchShape
    from alphacontours.render import draw

    with open(out_dir / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    fig = Figure(figsize=(4.5 * len(rows), 3.6))
    for i, row in enumerate(rows):
        ax = fig.add_subplot(1, len(rows), i + 1)
        if row["status"] == "ok":
            draw(ax, SketchShape.from_json(out_dir / row["output"]))
            ax.set_aspect("equal")
            ax.set_axis_off()
            ax.set_title(f"{row['file']}: area {float(row['area']):.4g}", fontsize=9)
        else:
            ax.text(0.5, 0.5, f"{row['file']}:\n{row['error']}", ha="center", wrap=True)
            ax.set_axis_off()
    fig.savefig(png, dpi=100, facecolor="white", bbox_inches="tight")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="*", default=None, choices=list(EXAMPLES))
    args = ap.parse_args()
    OUT.mkdir(exist_ok=True)
    shutil.copyfile(DEMO, OUT / "demo.svg")
    (OUT / "handles.json").write_text(json.dumps(HANDLES, indent=1) + "\n")
    for name, command in EXAMPLES.items():
        needs_deform = {"fmap", "batch"} & set(args.only or ())
        if args.only and name not in args.only and not (name == "deform" and needs_deform):
            continue
        if name == "batch":
            sk = OUT / "sketches"
            sk.mkdir(exist_ok=True)
            shutil.copyfile(DEMO, sk / "house.svg")
            shutil.copyfile(OUT / "deformed.json", sk / "house_deformed.json")
        run(name, command)
        if name == "mesh":
            draw_mesh_obj(OUT / "mesh.obj", OUT / "mesh.png")
        elif name == "batch":
            draw_batch(OUT / "batch", OUT / "batch.png")
        elif name == "gallery":
            for p in sorted((OUT / "gallery").glob("*.png")):
                shutil.copyfile(p, OUT / f"gallery_{p.name}")
        elif name == "demo":
            shutil.copyfile(OUT / "demo_out" / "demo_shape.png", OUT / "demo.png")
    # keep the pictures and the printed outputs; drop the bulky intermediate files
    junk_files = ("mesh.obj", "deformed.json", "demo.svg", "demo_out", "gallery", "batch")
    for junk in (*junk_files, "sketches"):
        p = OUT / junk
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
