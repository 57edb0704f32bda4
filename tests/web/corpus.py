"""The corpus of the page's golden tests: the bundled recordings (examples/data) and the logs the
Python tests write in the shapes real loggers write them (tests/python/logshapes.py), each with the
sensor it is calibrated for, and what `trical calibrate FILE --sensor S --output P.json --header P.h`
makes of it: its exit status, its standard output (the summary), its standard error's last line (the
message of a file or calibration it refuses) and the files it writes. The page must give the same
(tests/web/test_page.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Dict, List, Tuple

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "python"))


def _logshapes():
    """tests/python/logshapes.py, whose `from conftest import synthetic` is tests/python's conftest (not
    this folder's, which pytest has imported as `conftest`)."""
    import importlib.util

    if "logshapes" in sys.modules:
        return sys.modules["logshapes"]
    mine = sys.modules.get("conftest")
    spec = importlib.util.spec_from_file_location("_trical_python_conftest", ROOT / "tests" / "python" / "conftest.py")
    theirs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(theirs)
    sys.modules["conftest"] = theirs
    try:
        import logshapes
    finally:
        if mine is not None:
            sys.modules["conftest"] = mine
    return logshapes


logshapes = _logshapes()

DATA = ROOT / "examples" / "data"

#: (path under examples/data, sensor)
BUNDLED = [
    ("suarez_qmc5883l_mag/filtered_raw_data.csv", "mag"),
    ("ckexplorer_accmag/acc_mag_log.csv", "mag"),
    ("ckexplorer_accmag/acc_mag_log.csv", "accel"),
    ("ckexplorer_acc/acc_log.csv", "accel"),
    ("synthetic_imu/imu_log.csv", "accel"),
    ("synthetic_imu/imu_log.csv", "mag"),
    ("suarez_mpu6050_multipos/example_data_calibration.csv", "accel"),
    ("suarez_mpu6050_multipos/reference_calibrated_accel_avg_data.csv", "accel"),
]


def generated(folder: Path) -> List[Tuple[str, str]]:
    """The logs of tests/python/logshapes.py the page reads (written into folder), with their sensor."""
    f = str(folder)
    out = [
        (logshapes.serial_print(f), "mag"),
        (logshapes.serial_print(f, gyro=True, name="serial_gyro.txt"), "accel"),
        (logshapes.pose_statistics(f)[0], "accel"),
        (logshapes.labelled_poses_whitespace(f)[0], "accel"),
        (logshapes.phone_log(f), "mag"),
        (logshapes.bursty_serial_log(f), "accel"),
        (logshapes.microsecond_log(f), "accel"),
        (logshapes.capture_log_with_binary(f), "mag"),
        (logshapes.raw_counts_csv(f), "mag"),
        (logshapes.motioncal_print(f), "mag"),
        (logshapes.motioncal_print(f, name="motioncal_accel.txt"), "accel"),
    ]
    # a European spreadsheet's CSV (decimal comma, with and without '.' between thousands), the same as
    # UTF-16 with CRLF (PowerShell's >), and the two a reader must refuse with their cause
    euro = logshapes.european_csv(f)[0]
    out += [(euro, "accel"), (logshapes.european_csv(f, name="euro_thousands.csv", thousands=True)[0], "accel")]
    (folder / "euro_utf16.csv").write_bytes(Path(euro).read_text().replace("\n", "\r\n").encode("utf-16"))
    (folder / "euro_dot.csv").write_text("ax;ay;az\n" + "".join(f"{i},5;-2,25;9,75\n" for i in range(20)) + "1.5,25;2,5;3,5\n")
    out += [(str(folder / "euro_utf16.csv"), "accel"), (str(folder / "euro_dot.csv"), "accel"),
            (logshapes.us_thousands_csv(f), "accel")]
    # ROS echoes, ROS 1 and ROS 2, one row a record
    out += [(logshapes.rostopic_echo_mag(f)[0], "mag"), (logshapes.rostopic_echo_mag(f, name="mag2.echo", ros2=True)[0], "mag"),
            (logshapes.ros2_echo_imu(f)[0], "accel")]
    y = logshapes.mag_and_accel(500)[1]
    for name, line in (("kv.txt", "Mx {:.0f} My {:.0f} Mz {:.0f}"), ("eq.txt", "mx={:.0f} my={:.0f} mz={:.0f}"),
                       ("tuple.txt", "(({0:.0f}, {1:.0f}, {2:.0f}), ({0:.1f}, {1:.1f}, {2:.1f}))"),
                       ("brackets.txt", "[{:.0f}, {:.0f}, {:.0f}]")):
        path = folder / name
        path.write_text("".join(line.format(*row) + "\n" for row in y))
        out.append((str(path), "mag"))
    # refusals: three readings; readings on a circle (turned about one axis only); one reading repeated
    import math

    (folder / "three.csv").write_text("mx,my,mz\n1,2,3\n4,5,6\n7,8,10\n")
    (folder / "circle.csv").write_text("mx,my,mz\n" + "".join(
        f"{30 + 40 * math.cos(0.05 * k):.3f},{-10 + 40 * math.sin(0.05 * k):.3f},{5 + 0.01 * (k % 3):.3f}\n" for k in range(400)))
    (folder / "same.csv").write_text("mx,my,mz\n" + "1,2,3\n" * 50)
    rows = [f"{40 * math.sin(0.1 * k) * math.cos(0.37 * k):.3f},{40 * math.sin(0.1 * k) * math.sin(0.37 * k):.3f},"
            f"{40 * math.cos(0.1 * k):.3f}" for k in range(300)]
    rows[100] = "3,4,2.5e9"
    (folder / "spike.csv").write_text("mx,my,mz\n" + "\n".join(rows) + "\n")
    out += [(str(folder / n), "mag") for n in ("three.csv", "circle.csv", "same.csv", "spike.csv")]
    return [(p if isinstance(p, str) else p[0], s) for p, s in out]


def corpus(folder: Path) -> List[Tuple[str, str]]:
    """Every (path, sensor) of the corpus."""
    folder.mkdir(parents=True, exist_ok=True)
    return [(str(DATA / p), s) for p, s in BUNDLED] + generated(folder)


def cli_outcome(path: str, sensor: str, out: Path) -> Dict[str, object]:
    """What the CLI makes of one file: {"exit", "stdout", "message", "json", "header"}."""
    return cli_outcome_with(path, sensor, out, [])


def cli_outcome_with(path: str, sensor: str, out: Path, extra: List[str]) -> Dict[str, object]:
    """cli_outcome with more options (``--columns 3,4,5``)."""
    out.mkdir(parents=True, exist_ok=True)
    params, header = out / "params.json", out / "params.h"
    for p in (params, header):
        if p.exists():
            p.unlink()
    # run in the file's folder on its name: the summary's input line then names it as the page does
    result = subprocess.run([sys.executable, "-m", "trical", "calibrate", Path(path).name, "--sensor", sensor,
                             "--output", str(params.resolve()), "--header", str(header.resolve()), *extra],
                            capture_output=True, text=True, cwd=str(Path(path).parent))
    stdout = "\n".join(line for line in result.stdout.splitlines() if not line.startswith("  wrote "))
    if stdout.startswith("trical: error"):  # pragma: no cover
        stdout = ""
    err = [line for line in result.stderr.splitlines() if line.strip()]
    return {
        "exit": result.returncode,
        "stdout": stdout,
        "message": err[-1] if err and result.returncode != 0 else "",
        "json": params.read_text() if params.exists() else None,
        "header": header.read_text() if header.exists() else None,
    }


#: (path under examples/data or a logshapes function's name, sensor, --units) of the export golden tests
WITH_UNITS = [
    ("ckexplorer_accmag/acc_mag_log.csv", "mag", "gauss"),
    ("ckexplorer_acc/acc_log.csv", "accel", "g"),
    ("suarez_qmc5883l_mag/filtered_raw_data.csv", "mag", "counts"),
    ("synthetic_imu/imu_log.csv", "accel", "g"),
    ("phone_log", "mag", "uT"),
    ("labelled_poses_whitespace", "accel", "g"),
]

EXPORT_FORMATS = ["ardupilot", "ardupilot-qgc", "px4", "px4-qgc"]


def with_units(folder: Path) -> List[Tuple[str, str, str]]:
    out = []
    for name, sensor, units in WITH_UNITS:
        if "/" in name:
            out.append((str(DATA / name), sensor, units))
        else:
            made = getattr(logshapes, name)(str(folder))
            out.append((made if isinstance(made, str) else made[0], sensor, units))
    return out


def cli_exports(params: Path) -> Dict[str, Dict[str, object]]:
    """`trical export params.json --format F` for every F (run in params' folder): {F: {"exit", "text",
    "message"}}, and "packet": the bytes `trical send` writes (hex), or its error."""
    out: Dict[str, Dict[str, object]] = {}
    for f in EXPORT_FORMATS:
        r = subprocess.run([sys.executable, "-m", "trical", "export", params.name, "--format", f], capture_output=True,
                           text=True, cwd=str(params.parent))
        err = [line for line in r.stderr.splitlines() if line.strip()]
        out[f] = {"exit": r.returncode, "text": r.stdout if r.returncode == 0 else None,
                  "message": err[-1] if err and r.returncode != 0 else ""}
    from trical.autopilot import ExportError
    from trical.result import Calibration
    from trical.send import packet

    try:
        out["packet"] = {"hex": packet(Calibration.load(str(params))).data.hex()}
    except ExportError as exc:
        out["packet"] = {"error": str(exc)}
    return out
