"""curvedit batch: a folder with broken drawings among good ones, in parallel."""
import json
import os
import time

import rhino3dm as r

from drawings import nurbs, run_cli, write_drawing

BOW = lambda y, sag=1.5: [(0, y), (4, y + sag), (8, y + sag), (12, y)]  # noqa: E731


def make_folder(tmp_path, samples):
    src = tmp_path / "drawings"
    (src / "sub").mkdir(parents=True)
    for name in ("fig10_a", "fig10_b"):
        (src / f"{name}.3dm").write_bytes((samples / f"{name}.3dm").read_bytes())
    (src / "sub" / "fig10_c.3dm").write_bytes((samples / "fig10_c.3dm").read_bytes())
    (src / "broken.3dm").write_bytes(b"not a drawing")
    write_drawing(src / "crossing.3dm", [BOW(0), nurbs([(0, 3), (6, -1), (12, 3)], 1), BOW(6)])
    write_drawing(src / "unnamed.3dm", [BOW(0), BOW(3), BOW(6)], names=("a", "b", "c"))

    # Two setups in one drawing, the second by suffix, with its own divisions and angle.
    def extra(model):
        for curve, name in [(BOW(10), "edge1.2"), (BOW(13), "fold.2"), (BOW(16), "edge2.2")]:
            a = r.ObjectAttributes()
            a.Name = name
            if name == "fold.2":
                a.SetUserString("curvedit.divisions", "7")
                a.SetUserString("curvedit.angle", "-45")
            model.Objects.AddCurve(nurbs(curve), a)
    write_drawing(src / "two_setups.3dm", [BOW(0), BOW(3), BOW(6)], extra=extra)
    return src


def test_folder_with_broken_drawings(tmp_path, samples):
    src = make_folder(tmp_path, samples)
    out = tmp_path / "out"
    code, _, stderr = run_cli("batch", src, "-o", out, "--jobs", "2", "--divisions", "10")
    assert code == 1, stderr
    report = json.loads((out / "batch-report.json").read_text())
    by_file = {}
    for row in report["rows"]:
        by_file.setdefault(os.path.basename(row["file"]), []).append(row)
    assert {r["status"] for r in by_file["fig10_a.3dm"]} == {"ok"}
    assert by_file["broken.3dm"][0]["status"] == "failed" and "not a Rhino .3dm file" in by_file["broken.3dm"][0]["error"]
    assert "cross or touch" in by_file["crossing.3dm"][0]["error"]
    assert "no setup" in by_file["unnamed.3dm"][0]["error"]
    setups = {r["setup"]: r for r in by_file["two_setups.3dm"]}
    assert setups["main"]["divisions"] == 10 and setups["main"]["angle"] == 60
    assert setups["2"]["divisions"] == 7 and setups["2"]["angle"] == -45 and setups["2"]["status"] == "ok"
    assert report["totals"] == {**report["totals"], "files": 7, "setups": 6, "ok": 5, "failed": 3, "skipped": 0}
    assert (out / "sub" / "fig10_c.folded.3dm").exists()
    assert not (out / "broken.folded.3dm").exists()
    model = r.File3dm.Read(str(out / "two_setups.folded.3dm"))
    paths = {l.FullPath for l in model.Layers}
    assert {"CURVED.IT::run 1", "CURVED.IT::run 2"} <= paths
    md = (out / "batch-report.md").read_text()
    assert "| broken.3dm | * | failed |" in md and "7 files, 6 setups: 5 ok, 3 failed" in md
    assert (src / "broken.3dm").read_bytes() == b"not a drawing"


def test_rerun_skips_up_to_date_outputs_unless_forced(tmp_path, samples):
    src = tmp_path / "in"
    src.mkdir()
    (src / "a.3dm").write_bytes((samples / "fig10_a.3dm").read_bytes())
    out = tmp_path / "out"
    assert run_cli("batch", src, "-o", out, "--jobs", "1")[0] == 0
    first = (out / "a.folded.3dm").stat().st_mtime
    time.sleep(0.01)
    code, _, stderr = run_cli("batch", src, "-o", out)
    assert code == 0 and "skipped" in stderr
    assert (out / "a.folded.3dm").stat().st_mtime == first
    assert run_cli("batch", str(src / "*.3dm"), "-o", out, "--force")[0] == 0
    assert (out / "a.folded.3dm").stat().st_mtime > first


def test_outputs_inside_the_input_folder_are_not_read_back(tmp_path, samples):
    src = tmp_path / "in"
    src.mkdir()
    (src / "a.3dm").write_bytes((samples / "fig10_a.3dm").read_bytes())
    for _ in range(2):
        code, _, _ = run_cli("batch", src, "-o", src / "folded", "--force")
        assert code == 0
    report = json.loads((src / "folded" / "batch-report.json").read_text())
    assert report["totals"]["files"] == 1


def test_bad_arguments_exit_2(tmp_path, samples):
    assert run_cli("batch", tmp_path / "nothing-*.3dm", "-o", tmp_path / "o")[0] == 2
    assert run_cli("batch", samples / "fig10_a.3dm", "-o", tmp_path / "o", "--jobs", "zero")[0] == 2
    assert run_cli("batch", samples / "fig10_a.3dm", "-o", tmp_path / "o", "--angle", "500")[0] == 2
    (tmp_path / "file").write_text("x")
    assert run_cli("batch", samples / "fig10_a.3dm", "-o", tmp_path / "file")[0] == 2
