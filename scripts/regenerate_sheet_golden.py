"""Regenerate tests/golden_sheet/*.json from the sheet model's sample drawings.

    python scripts/regenerate_sheet_golden.py [SAMPLE ...]

With sample names (``sheet_bean``), only their golden files are written.

Run only on purpose, and say in the commit why the answers changed.
"""
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from sheet_golden_case import GOLDEN, fold_sheet_sample, sheet_samples  # noqa: E402


def main():
    GOLDEN.mkdir(exist_ok=True)
    only = set(sys.argv[1:])
    unknown = sorted(only - {path.stem for path in sheet_samples()})
    if unknown:
        raise SystemExit(f"unknown sample {unknown[0]}: one of {', '.join(p.stem for p in sheet_samples())}")
    for path in sheet_samples():
        if only and path.stem not in only:
            continue
        record = fold_sheet_sample(path)
        (GOLDEN / f"{path.stem}.json").write_text(json.dumps(record, indent=1) + "\n")
        means = ", ".join(f"{c[1]:.6g}" for c in record["crease_angles"])
        print(f"{path.stem}: {record['triangles']} triangles, strain {record['max_strain']:.2e}, "
              f"bending {record['bending_energy']:.6g}, crease means {means}")


if __name__ == "__main__":
    main()
