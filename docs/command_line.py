"""Run every picture-making subcommand of ``alphacontours`` on the demo sketch and write
the pictures shown in docs/command_line.md into docs/command_line/ (downscaled to 720
pixels wide, palette PNGs).

    python docs/command_line.py          # about 2 minutes on two cores

The second sketch of ``fmap`` is the demo mirrored, rotated by 8 degrees and stretched by
10 % (written to a temporary folder, not into the project).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "command_line"
WIDTH = 720

#: name -> arguments after ``alphacontours`` ({sketch}, {other}, {tmp}, {png} filled in);
#: the same commands as in docs/command_line.md.
COMMANDS = {
    "shape": "shape {sketch} -o {png}",
    "eigs": "eigs {sketch} -k 6 -o {png}",
    "steklov": "steklov {sketch} -k 6 -o {png}",
    "heat": "heat {sketch} --source 200,250 -o {png}",
    "harmonic": "harmonic {sketch} --value 50,100,0 --value 380,340,1 -o {png}",
    "deform": "deform {sketch} --handles {tmp}/handles.json --png {png} -o {tmp}/deformed.svg",
    "fmap": "fmap {sketch} {other} --out-correspondence {tmp}/corr.json -o {png}",
}

#: Keep the bottom of the walls and pull the top of the roof to the right.
HANDLES = {
    "fixed": [[60.0, 355.0], [190.0, 355.0], [320.0, 355.0]],
    "handles": [{"from": [202.0, 84.0], "to": [250.0, 95.0]}],
}


def _mirrored(sketch_path: Path, out: Path) -> None:
    sys.path.insert(0, str(ROOT / "python"))
    import alphacontours as ac

    sk = ac.load(sketch_path)
    x0, y0, x1, y1 = sk.bbox
    c = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    t = np.radians(8.0)
    rot = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    strokes = [(s - c) @ rot.T * np.array([-1.1, 1.0]) + c for s in sk.strokes]
    ac.Sketch(strokes, closed=sk.closed).save_json(out)


def _shrink(png: Path) -> None:
    im = Image.open(png).convert("RGB")
    h = round(im.height * WIDTH / im.width)
    im = im.resize((WIDTH, h), Image.LANCZOS).quantize(colors=128, method=Image.MEDIANCUT)
    im.save(png, optimize=True)


def main() -> int:
    sketch = ROOT / "python" / "alphacontours" / "data" / "demo_sketch.svg"
    OUT.mkdir(parents=True, exist_ok=True)
    env_path = str(ROOT / "python")
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "handles.json").write_text(json.dumps(HANDLES))
        other = Path(tmp) / "mirrored.json"
        _mirrored(sketch, other)
        only = set(sys.argv[1:])  # names of commands to redo (default: all)
        for name, args in COMMANDS.items():
            if only and name not in only:
                continue
            png = OUT / f"{name}.png"
            argv = args.format(sketch=sketch, other=other, tmp=tmp, png=png).split()
            code = "import sys; from alphacontours.cli import main; sys.exit(main(sys.argv[1:]))"
            r = subprocess.run(
                [sys.executable, "-c", code, *argv],
                env={"PYTHONPATH": env_path, "PATH": ""},
                capture_output=True,
                text=True,
                check=False,
            )
            if r.returncode != 0:
                print(f"{name}: exit {r.returncode}: {r.stderr.strip()}", file=sys.stderr)
                return 1
            _shrink(png)
            print(f"{png.relative_to(ROOT)}: {png.stat().st_size // 1024} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
