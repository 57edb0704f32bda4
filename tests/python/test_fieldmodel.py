"""The Earth's field as a check (issue 23, item 3): trical.local_field (the WMM through pygeomag, the
extra trical[field]), reason field_mismatch (judged in C: src/verdict.c), the heading estimate at the
model's dip, --location / --date / --local-field of calibrate and align, and the missing extra.
"""
import builtins
import json

import numpy as np
import pytest

import trical
from trical import _trical, fieldmodel
import trical.cli
from trical.cli import common

from conftest import EXAMPLES_DATA, run_trical

pytest.importorskip("pygeomag")  # the test extra installs it (pyproject.toml); without it, test_missing_extra_* only

# NOAA NCEI, WMM2025_TEST_VALUES.txt (https://www.ncei.noaa.gov/sites/default/files/2025-02/WMM2025_TEST_VALUES.txt;
# also Table 6 of the WMM2025 report, Chulliat et al. 2025): year, height km, lat, lon, F nT, I deg, D deg.
# Published rounded to 0.1 nT and 0.01 degrees.
WMM2025_TEST_VALUES = [
    (2025.0, 0.0, 80.0, 0.0, 55178.5, 83.21, 1.28),
    (2025.0, 0.0, 0.0, 120.0, 41064.3, -14.93, -0.16),
    (2025.0, 0.0, -80.0, 240.0, 54698.2, -72.00, 68.78),
]


@pytest.mark.parametrize("year,height_km,lat,lon,F,I,D", WMM2025_TEST_VALUES)
def test_wmm2025_published_values(year, height_km, lat, lon, F, I, D):
    local = trical.local_field(lat, lon, height_km * 1000, year)
    assert local.model == "WMM-2025"
    # The published rounding (0.05 nT, 0.005 degrees) and pygeomag's slightly different synthesis of the
    # same coefficients (its README: agreement to the published digits) against the model's own stated
    # uncertainty (WMM2025 error model: F 138 nT, I 0.20 degrees): the tolerance is the rounding, a
    # thousandth of that uncertainty.
    assert local.strength_nT == pytest.approx(F, abs=0.1)
    assert local.inclination_deg == pytest.approx(I, abs=0.006)
    assert local.declination_deg == pytest.approx(D, abs=0.006)
    assert (local.strength_se_nT, local.inclination_se_deg) == (138.0, 0.20)
    assert local.strength_in("uT") == pytest.approx(F / 1000) and local.strength_in("gauss") == pytest.approx(F / 1e5)
    assert local.strength_in("counts") is None


def test_outside_life_span_and_place():
    with pytest.raises(trical.FieldModelError, match="no field for 2031"):
        trical.local_field(52, 4, 0, 2031.5)
    with pytest.raises(trical.FieldModelError, match="latitude"):
        trical.local_field(95, 4, 0, 2026.0)


def test_settings_for_the_core():
    local = trical.local_field(-35.0, 149.0, 600, 2026.0)  # Canberra: dip negative (south)
    s = local.settings("uT")
    assert s["field_expected"] == pytest.approx(local.strength_nT / 1000)
    assert s["field_tolerance"] == pytest.approx(fieldmodel.FIELD_TOLERANCE * s["field_expected"])
    assert s["heading_dip_source"] == _trical.DIP_MODEL and s["heading_dip_deg"] == pytest.approx(-local.inclination_deg)
    assert "field_expected" not in local.settings("counts") and "field_expected" not in local.settings(None)
    m = local.settings(None, measured_dip_deg=-66.0)
    assert m["heading_dip_source"] == _trical.DIP_MEASURED and m["heading_dip_deg"] == 66.0
    assert m["dip_tolerance_deg"] == fieldmodel.DIP_TOLERANCE_DEG


def _sphere_log(path, scale, seed=1, field_uT=49.44):
    """A magnetometer turned over the whole sphere in a field of field_uT, written in units of
    scale uT (1: uT; 0.01: gauss read as uT)."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(800, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    T = np.array([[1.05, 0.03, 0.0], [0.03, 0.97, 0.02], [0.0, 0.02, 1.0]])
    y = (field_uT * u @ T.T + [12.0, -7.0, 3.0] + rng.normal(scale=0.2, size=(800, 3))) * scale
    np.savetxt(path, y, delimiter=",", header="mx,my,mz", comments="")
    return path


# 52.0 N, 4.37 E (Delft), 10 m, 2026-03-14: WMM-2025 gives 49.44 uT, dip 67.2 degrees.
PLACE = ("--location", "52.0,4.37,10", "--date", "2026-03-14")


def test_right_unit_good_wrong_unit_mismatch(tmp_path):
    """Readings in uT declared as uT: good; the same in gauss declared as uT (1/100 of the field): reason
    field_mismatch, usable (exit 0), whose message names gauss; --require good: exit 3."""
    good = _sphere_log(tmp_path / "uT.csv", 1.0)
    p = run_trical("calibrate", good, "--sensor", "mag", "--units", "uT", *PLACE, "-o", tmp_path / "a.json")
    assert p.returncode == 0, p.stderr
    d = json.loads((tmp_path / "a.json").read_text())
    assert d["verdict"] == "good" and not d["reasons"]
    assert d["heading"]["dip_source"] == "model" and d["heading"]["dip_deg"] == pytest.approx(67.2, abs=0.1)
    assert d["settings"]["field_expected"] == pytest.approx(49.44, abs=0.01)
    assert "field model: WMM-2025" in p.stdout

    wrong = _sphere_log(tmp_path / "gauss.csv", 0.01)
    p = run_trical("calibrate", wrong, "--sensor", "mag", "--units", "uT", *PLACE, "-o", tmp_path / "b.json")
    assert p.returncode == 0, p.stderr
    d = json.loads((tmp_path / "b.json").read_text())
    codes = [r["code"] for r in d["reasons"]]
    assert d["verdict"] == "usable" and "field_mismatch" in codes
    message = next(r["message"] for r in d["reasons"] if r["code"] == "field_mismatch")
    assert "likely in gauss" in message and "trical: warning: field_mismatch" in p.stderr
    p = run_trical("calibrate", wrong, "--sensor", "mag", "--units", "gauss", *PLACE)
    assert p.returncode == 0 and "field_mismatch" not in p.stderr + p.stdout
    p = run_trical("calibrate", wrong, "--sensor", "mag", "--units", "uT", *PLACE, "--require", "good")
    assert p.returncode == 3 and "likely in gauss" in p.stderr


def test_disturbed_place(tmp_path):
    """A field 40 % stronger than the model's at the place (iron nearby): field_mismatch, which says
    disturbed, not a unit; 20 % stronger, within the 30 % tolerance: nothing."""
    for factor, fires in ((1.4, True), (1.2, False)):
        path = _sphere_log(tmp_path / f"{factor}.csv", 1.0, field_uT=49.44 * factor / 1.0073)
        p = run_trical("calibrate", path, "--sensor", "mag", "--units", "uT", *PLACE)
        assert p.returncode == 0, p.stderr
        assert ("field_mismatch" in p.stderr) == fires, p.stderr
        if fires:
            assert "disturbed" in p.stderr


def test_counts_compare_no_strength(tmp_path):
    path = _sphere_log(tmp_path / "counts.csv", 1000 / 4.0)  # counts of a 4 uT / 1000 LSB sensor
    p = run_trical("calibrate", path, "--sensor", "mag", *PLACE, "-o", tmp_path / "c.json")
    assert p.returncode == 0, p.stderr
    d = json.loads((tmp_path / "c.json").read_text())
    assert d["settings"]["field_expected"] == 0 and d["verdict"] == "good"
    assert "strength not compared" in p.stdout


def test_local_field_scales_output(tmp_path):
    path = _sphere_log(tmp_path / "uT.csv", 0.01)
    p = run_trical("calibrate", path, "--sensor", "mag", "--units", "gauss", *PLACE, "--local-field",
                   "-o", tmp_path / "d.json")
    assert p.returncode == 0, p.stderr
    d = json.loads((tmp_path / "d.json").read_text())
    assert d["output_unit"] == "uT" and d["field"] == pytest.approx(49.44, abs=0.01)
    cal = trical.Calibration.load(tmp_path / "d.json")
    raw = np.loadtxt(path, delimiter=",", skiprows=1)
    assert np.median(np.linalg.norm(cal.apply(raw), axis=1)) == pytest.approx(49.44, rel=0.01)


def test_align_dip_checked(tmp_path):
    """The bundled paired log dips 64 degrees: at Paris (WMM 64.4) no mismatch; at the equator (-14.8)
    field_mismatch, cause dip; the heading estimate at the measured dip either way."""
    log = EXAMPLES_DATA / "synthetic_imu" / "imu_log.csv"
    for place, fires in (("48.85,2.35", False), ("0,120", True)):
        p = run_trical("align", log, "--location", place, "--date", "2026-01-01", "-o", tmp_path / "j.json")
        assert p.returncode == 0, p.stderr
        d = json.loads((tmp_path / "j.json").read_text())
        mag = d["mag"]
        assert mag["heading"]["dip_source"] == "measured"
        assert ("field_mismatch" in [r["code"] for r in mag["reasons"]]) == fires
        assert (mag["verdict"] == "usable") == fires


@pytest.mark.parametrize("args,words", [
    (("--sensor", "accel", "--location", "52,4"), "--location is for a magnetometer"),
    (("--sensor", "mag", "--date", "2026-01-01"), "--date needs --location"),
    (("--sensor", "mag", "--location", "52"), "LAT,LON"),
    (("--sensor", "mag", "--location", "52,4", "--date", "14.3.2026"), "YYYY-MM-DD"),
    (("--sensor", "mag", "--location", "52,4", "--date", "2035-01-01"), "no field for 2035"),
    (("--sensor", "mag", "--location", "52,4", "--heading-dip", "60"), "both give the dip"),
    (("--sensor", "mag", "--location", "52,4", "--local-field", "--field", "2"), "--local-field sets --field"),
])
def test_usage_errors(tmp_path, args, words):
    path = _sphere_log(tmp_path / "uT.csv", 1.0)
    p = run_trical("calibrate", path, *args)
    assert p.returncode == 2 and words in p.stderr and "Traceback" not in p.stderr, p.stderr


def test_missing_extra(monkeypatch, tmp_path, capsys):
    """Without pygeomag: FieldModelError naming the extra; the CLI's one line, exit 2 (CLIError)."""
    real = builtins.__import__

    def no_pygeomag(name, *args, **kwargs):
        if name == "pygeomag" or name.startswith("pygeomag."):
            raise ImportError("No module named 'pygeomag'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pygeomag)
    with pytest.raises(trical.FieldModelError, match=r"pip install 'trical\[field\]'"):
        trical.local_field(52, 4, 0, 2026.0)
    with pytest.raises(common.CLIError) as exc:
        common.located_field("52,4", None, False, "mag")
    assert exc.value.code == common.EXIT_INPUT and "\n" not in exc.value.message
    assert "trical[field]" in exc.value.message
    path = _sphere_log(tmp_path / "uT.csv", 1.0)
    code = trical.cli.main(["calibrate", str(path), "--sensor", "mag", "--location", "52,4"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "trical[field]" in err, err
