"""The learning-curve comparison used to check a retrain against a committed run."""

import math

from multigait_control.training.compare import compare_curves, main, read_curve


def _write(path, rows, header=("iteration", "metrics_vel_error", "action_std")):
    path.write_text(",".join(header) + "\n" + "".join(",".join(str(v) for v in r) + "\n" for r in rows))
    return path


def test_windows_cover_shared_iterations_only(tmp_path):
    a = read_curve(_write(tmp_path / "a.csv", [(i, 0.5, 1.0) for i in range(1, 250)]))
    # The retrain got to 180, re-logged 150 after a resume, and left one cell empty.
    b_rows = [(i, 0.4, 0.9) for i in range(1, 181)] + [(150, 0.1, 0.9)]
    b_rows[9] = (10, "", 0.9)
    b = read_curve(_write(tmp_path / "b.csv", b_rows))
    assert b[150]["metrics_vel_error"] == 0.1 and math.isnan(b[10]["metrics_vel_error"])
    rows = compare_curves(a, b, window=100, columns=("metrics_vel_error", "action_std"))
    assert [(r["start"], r["n"]) for r in rows] == [(0, 99), (100, 81)]
    ref, cand = rows[0]["metrics_vel_error"]
    assert ref == 0.5 and abs(cand - 0.4) < 1e-12    # the NaN cell is skipped
    ref, cand = rows[1]["metrics_vel_error"]
    assert ref == 0.5 and abs(cand - (0.4 * 80 + 0.1) / 81) < 1e-12


def test_cli_refuses_missing_file_and_disjoint_curves(tmp_path, capsys):
    a = _write(tmp_path / "a.csv", [(i, 0.5, 1.0) for i in range(1, 10)])
    b = _write(tmp_path / "b.csv", [(i, 0.5, 1.0) for i in range(20, 30)])
    assert main([str(a), str(b), "--columns", "metrics_vel_error"]) == 1
    assert "share no iteration" in capsys.readouterr().out
    try:
        main([str(a), str(tmp_path / "none.csv")])
    except SystemExit as e:
        assert e.code == 2
    else:
        raise AssertionError("a missing curve file must be refused")
    assert main([str(a), str(a), "--columns", "metrics_vel_error", "action_std"]) == 0
    assert "( +0.000)" in capsys.readouterr().out
