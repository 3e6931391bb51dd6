"""Make the README's pictures: fold bundled samples, render them with `curvedit preview`.

    pip install -e '.[plot]' && python scripts/make_pictures.py
"""
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PICTURES = [("fig10_h", 30, 90), ("fig10_b", 40, -70)]


def main():
    with tempfile.TemporaryDirectory() as tmp:
        for name, divisions, angle in PICTURES:
            out = Path(tmp) / f"{name}.3dm"
            base = [sys.executable, "-m", "curvedit_rhino.cli"]
            subprocess.run(base + ["fold", str(ROOT / "samples_3dm" / f"{name}.3dm"), "-o", str(out),
                                   "--edge1", "edge1", "--fold", "fold", "--edge2", "edge2",
                                   "--divisions", str(divisions), "--angle", str(angle)], check=True)
            png = ROOT / "docs" / f"{name}_folded.png"
            subprocess.run(base + ["preview", str(out), "--png", str(png),
                                   "--title", f"{name}: {divisions} divisions, fold angle {angle}"], check=True)


if __name__ == "__main__":
    main()
