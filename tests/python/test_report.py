"""``trical report``: every figure file on both bundled examples, and clean failures."""

import numpy as np
import pytest

import trical
from conftest import EXAMPLES_DATA, run_trical, synthetic
from trical.report import FIGURES, PAPER_FIGURES, subsample_indices

EXAMPLES = [
    pytest.param(EXAMPLES_DATA / "suarez_qmc5883l_mag" / "filtered_raw_data.csv", "mag", id="mag"),
    pytest.param(EXAMPLES_DATA / "ckexplorer_acc" / "acc_log.csv", "accel", id="accel"),
]
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("path, sensor", EXAMPLES)
def test_report_writes_every_file(tmp_path, path, sensor):
    out = tmp_path / "report"
    # 300 readings for the two gradient descents keep this test fast (the default is 1000)
    r = run_trical("report", path, "--sensor", sensor, "--output-dir", out, "--descent-samples", 300,
                   "--paper-figures")
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    written = sorted(p.name for p in out.iterdir())
    assert written == sorted(FIGURES + PAPER_FIGURES + ("params.json", "summary.txt"))
    for name in FIGURES + PAPER_FIGURES:
        data = (out / name).read_bytes()
        assert data.startswith(PNG), name
        assert 10_000 < len(data) < 600_000, (name, len(data))
    cal = trical.Calibration.load(out / "params.json")
    assert cal.sensor == sensor and cal.method == trical.DEFAULT_METHODS[sensor]
    summary = (out / "summary.txt").read_text()
    assert "300 of" in summary and "paper" in summary and "quartic" in summary
    assert summary.strip() in r.stdout
    assert "verdict:" in summary and "coverage:" in summary


def test_report_leads_with_the_users_figures(tmp_path):
    """Without --paper-figures: the calibration's own figures only, no descents run."""
    out = tmp_path / "report"
    r = run_trical("report", EXAMPLES_DATA / "ckexplorer_acc" / "acc_log.csv", "--sensor", "accel", "-d", out)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(FIGURES + ("params.json", "summary.txt"))
    assert "--paper-figures adds" in r.stdout


def test_report_on_bad_input_writes_nothing(tmp_path):
    (tmp_path / "two.csv").write_text("a,b\n1,2\n3,4\n")
    out = tmp_path / "report"
    r = run_trical("report", tmp_path / "two.csv", "--sensor", "mag", "-d", out)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_report_when_the_calibration_fails(tmp_path):
    y = np.array([0.0, 0.0, 1.0]) + 1e-3 * np.random.default_rng(0).normal(size=(100, 3))
    path = tmp_path / "flat.csv"
    path.write_text("x,y,z\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in y) + "\n")
    out = tmp_path / "report"
    r = run_trical("report", path, "--sensor", "accel", "-d", out)
    assert r.returncode == 3 and "Traceback" not in r.stderr
    assert not out.exists()


def test_report_in_process_small(tmp_path):
    # the figures are plain matplotlib Figures (no pyplot state) and render to PNG bytes
    from trical.io import read_readings
    from trical.report import build_report

    y, _, _ = synthetic(n=120, sensor="mag", sigma=0.01, seed=8)
    path = tmp_path / "m.csv"
    path.write_text("mx,my,mz\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in y) + "\n")
    s = read_readings(str(path))
    cal = trical.calibrate(s.data, sensor="mag")
    rep = build_report(s, cal, sensor="mag", descent_samples=50, paper=True)
    files = rep.render(dpi=40)
    assert set(files) == set(FIGURES) | set(PAPER_FIGURES) | {"summary.txt"}
    assert all(files[name].startswith(PNG) for name in FIGURES + PAPER_FIGURES)
    assert "50 of 120 readings" in rep.summary_text
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []


def test_subsample_indices():
    assert subsample_indices(5, 10).tolist() == [0, 1, 2, 3, 4]
    idx = subsample_indices(22745, 1000)
    assert len(idx) == 1000 and idx[0] == 0 and idx[-1] == 22744
    assert np.all(np.diff(idx) > 0)
    steps = np.diff(idx)
    assert steps.max() - steps.min() <= 1  # evenly spaced


def test_figures_when_a_descent_fails(tmp_path):
    # paper or quartic may fail on poorly covered data while the main calibration succeeds:
    # the figures then say so in the panel instead of failing the report
    from trical.io import read_readings
    from trical.report import DescentRun, Report, _comparison_figure, _convergence_figure

    y, _, _ = synthetic(n=60, sensor="accel", sigma=0.01, seed=9)
    path = tmp_path / "a.csv"
    path.write_text("ax,ay,az\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in y) + "\n")
    s = read_readings(str(path))
    failed = DescentRun("paper", error="the solution collapsed")
    ok = DescentRun("quartic", cal=trical.calibrate(s.data, sensor="accel", method="quartic", trace=True))
    figs = {"convergence.png": _convergence_figure(failed, "accel", s, 60),
            "comparison.png": _comparison_figure(failed, ok, "accel", s, 60)}
    files = Report(figs, "x").render(dpi=40)
    assert all(files[name].startswith(PNG) for name in figs)
    texts = [t.get_text() for t in figs["convergence.png"].axes[0].texts]
    assert any("paper failed" in t and "collapsed" in t for t in texts)
