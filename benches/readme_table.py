"""The per-sketch table of docs/benchmarks.md, from the benchmark outputs.

Run (from the repository root) after ``benches/table2.py --json docs/table2.json`` and
``benches/compare_original.py`` (which writes docs/original_differences.md)::

    python benches/readme_table.py

Rewrites the block between ``<!-- corpus-table:start -->`` and ``<!-- corpus-table:end -->``
in docs/benchmarks.md: per corpus sketch, strokes, samples, alpha and time of the default pipeline
(table2), the like-for-like time and speed-up over the original, our area over the
classical alpha shape's and the IoU with the original's shape (section 1 of
original_differences.md), and IoU(h, h/4) (section 5).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
START, END = "<!-- corpus-table:start -->", "<!-- corpus-table:end -->"


def md_rows(text: str, header: str) -> dict[str, list[str]]:
    """The rows (first cell -> cells) of the markdown table whose header starts so."""
    lines = text.splitlines()
    out: dict[str, list[str]] = {}
    for i, line in enumerate(lines):
        if line.startswith(header):
            for row in lines[i + 2 :]:
                if not row.startswith("|"):
                    break
                cells = [c.strip() for c in row.strip().strip("|").split("|")]
                out[cells[0]] = cells
            break
    return out


def ms(v: float | None) -> str:
    """Seconds as milliseconds, 3 significant digits or so."""
    return "–" if v is None else f"{1e3 * v:.0f}" if v >= 0.1 else f"{1e3 * v:.1f}"


def main() -> int:
    t2 = json.loads((ROOT / "docs" / "table2.json").read_text())
    diff = (ROOT / "docs" / "original_differences.md").read_text()
    s1 = md_rows(diff, "| sketch | samples | alpha | IoU default")
    s5 = md_rows(diff, "| sketch | alpha | IoU(alpha, 1.25 alpha)")
    lines = [
        "| sketch | strokes | samples | alpha | ours ms | like for like ms | original s "
        "| speed-up | area / alpha shape | IoU vs original: ours / original's options "
        "| IoU(h, h/4) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in t2["rows"]:
        stem, ext = r["file"].rsplit(".", 1)
        keys = [f"{r['source']}__{stem}__{ext}", f"{r['source']}__{stem}"]
        one = next((s1[k] for k in keys if k in s1), None)
        five = s5.get(f"{r['source']}/{r['file']}")
        orig, lfl = r.get("orig_s"), r.get("lfl_s")
        ok = r.get("orig_status") == "ok"
        speed = f"{orig / lfl:.0f}x" if ok and orig and lfl else "– (crash)" if not ok else "–"
        lines.append(
            f"| {r['source']}/{r['file']} | {r['strokes']} | {r.get('samples', '–')} "
            f"| {r.get('alpha', float('nan')):.4g} | {ms(r.get('ours_s'))} | {ms(lfl)} "
            f"| {orig if orig is not None else '–'} | {speed} "
            f"| {one[6] if one else '–'} | {f'{one[3]} / {one[5]}' if one else '–'} "
            f"| {five[4] if five else '–'} |"
        )
    readme = ROOT / "docs" / "benchmarks.md"
    text = readme.read_text()
    if START not in text or END not in text:
        print(f"readme_table: {readme} has no {START} ... {END} block", file=sys.stderr)
        return 2
    block = f"{START}\n" + "\n".join(lines) + f"\n{END}"
    text = re.sub(re.escape(START) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S)
    readme.write_text(text)
    print(f"readme_table: {len(lines) - 2} rows")
    return 0


if __name__ == "__main__":
    sys.exit(main())
