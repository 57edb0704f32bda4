"""The figures of ``trical report``, drawn with matplotlib: what a user needs to judge a
calibration, and (``paper=True``) the paper's section IV figures.

Figures are built on :class:`matplotlib.figure.Figure` objects with the Agg canvas, never
through pyplot, so that importing this module changes no global matplotlib state (it works
on a machine without a display and inside a notebook alike).

* ``coverage.png``: the calibrated directions on an equal-area map with the C core's 106 cells,
  those holding a reading shaded, the emptiest region marked.
* ``residuals.png``: the histogram of |calibrated| / field - 1 against the normal: outliers.
* ``convergence.png`` (paper=True): the cost J of eq. 11 per iteration of Algorithm 1 (method ``paper``),
  log scale: the paper's Figs. 1 and 2.
* ``comparison.png`` (paper=True): ``paper`` (descent on J, eq. 11) against ``quartic`` (descent on J0,
  eq. 7), both evaluated with J and J0 at every iterate, against iteration and against time:
  Fig. 3.
* ``magnitude.png``: |raw| / mean|raw| before and |calibrated| / field after, per reading:
  Figs. 4 and 5.
* ``projections.png``: the point cloud before and after calibration, projected on the xy, xz
  and yz planes, with the unit circle.

The two gradient descents need thousands of iterations, each over every reading, so they run
on at most ``descent_samples`` readings taken evenly through the file (the figures say so).
"""

from __future__ import annotations

import importlib.util
import io as _io
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Dict, List, Optional

import numpy as np

from . import _trical
from .calibration import calibrate
from .errors import CalibrationError, InputError

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["Report", "build_report", "subsample_indices", "missing_matplotlib", "FIGURES", "PAPER_FIGURES"]

#: the figure files, in the order they are described
FIGURES = ("magnitude.png", "projections.png", "coverage.png", "residuals.png")

#: the paper's figures (``build_report(paper=True)``, ``trical report --paper-figures``)
PAPER_FIGURES = ("convergence.png", "comparison.png")

#: most points drawn in one scatter panel (the file stays small; the figure says so)
MAX_SCATTER = 2500

_SENSOR = {"accel": "accelerometer", "mag": "magnetometer"}
_PAPER = "#1f77b4"
_QUARTIC = "#d62728"
_BEFORE = "#ff7f0e"
_AFTER = "#2ca02c"


def missing_matplotlib() -> Optional[str]:
    """What to install when matplotlib (the extra ``trical[report]``) is missing, else None.
    matplotlib is imported when the first figure is made: the other commands start without it."""
    if importlib.util.find_spec("matplotlib") is None:
        return ("trical report draws its figures with matplotlib, which is not installed: pip install "
                "'trical[report]' (in the repository: pip install '.[report]')")
    return None


def _figure(**kwargs: Any) -> "Figure":
    """A matplotlib Figure with the constrained layout (not registered with pyplot)."""
    from matplotlib.figure import Figure

    return Figure(layout="constrained", **kwargs)


def subsample_indices(n: int, most: int) -> np.ndarray:
    """At most ``most`` indices out of range(n), evenly spaced, first and last included."""
    if n <= most:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, most)).astype(np.int64))


@dataclass
class DescentRun:
    """One run of a gradient descent (paper or quartic) for the convergence figures."""

    method: str
    cal: object = None               # the Calibration, or None when it failed
    error: Optional[str] = None      # why it failed
    wall_s: float = float("nan")     # wall time around trical.calibrate (includes the binding)

    @property
    def ok(self) -> bool:
        return self.cal is not None

    def traces(self):
        """(J, J0) per iterate, whichever is the solver's own cost."""
        own = np.asarray(self.cal.cost_trace, dtype=float)
        other = self.cal.cost_other_trace
        other = None if other is None else np.asarray(other, dtype=float)
        if self.method == "paper":
            return own, other
        return other, own

    def seconds_per_iteration(self) -> float:
        iters = max(int(self.cal.iterations), 1)
        return float(self.cal.elapsed_s) / iters


@dataclass
class Report:
    figures: Dict[str, "Figure"]
    summary_text: str
    warnings: List[str] = field(default_factory=list)

    def render(self, dpi: int = 100) -> Dict[str, bytes]:
        """Every file of the report as bytes: the PNG figures and summary.txt."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        out: Dict[str, bytes] = {}
        for name, fig in self.figures.items():
            buf = _io.BytesIO()
            FigureCanvasAgg(fig)
            fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": "trical report"})
            out[name] = _small_png(buf.getvalue())
        out["summary.txt"] = (self.summary_text + "\n").encode("utf-8")
        return out


def _small_png(data: bytes) -> bytes:
    """The PNG with a 256-colour palette (a third of the size, no visible change in these
    line and scatter plots); unchanged when Pillow (a matplotlib dependency) is missing."""
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover
        return data
    image = Image.open(_io.BytesIO(data)).convert("RGB")
    out = _io.BytesIO()
    image.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(
        out, format="PNG", optimize=True)
    small = out.getvalue()
    return small if len(small) < len(data) else data


def close_all() -> None:
    """Nothing to close: figures are not registered with pyplot (kept for callers)."""


def _run_descent(data: np.ndarray, sensor: str, method: str, canonical: str) -> DescentRun:
    run = DescentRun(method)
    t0 = time.perf_counter()
    try:
        run.cal = calibrate(data, sensor=sensor, method=method, canonical=canonical, trace=True, force=True)
    except (InputError, CalibrationError) as exc:
        run.error = " ".join(str(exc).split())
    run.wall_s = time.perf_counter() - t0
    if run.ok and run.cal.cost_trace is None:  # pragma: no cover (trace=True asks for it)
        run.error, run.cal = "the solver returned no cost trace", None
    return run


def _source_line(samples) -> str:
    """The file (its folder and name only) and the columns used."""
    src = samples.source
    if src != "<stdin>":
        parts = src.replace("\\", "/").rstrip("/").split("/")
        src = "/".join(parts[-2:])
    return f"{src}, columns {', '.join(samples.names)}"


def _failed_panel(ax, run: DescentRun) -> None:
    ax.text(0.5, 0.5, f"{run.method} failed:\n{run.error}", transform=ax.transAxes,
            ha="center", va="center", wrap=True, fontsize=9, color=_QUARTIC)


def _convergence_figure(run: DescentRun, sensor: str, samples, n_used: int) -> "Figure":
    fig = _figure(figsize=(8, 5))
    ax = fig.add_subplot()
    n = samples.data.shape[0]
    sub = (f"all {n} readings" if n_used == n else
           f"{n_used} of {n} readings, evenly spaced (each iteration is O(N))")
    fig.suptitle(f"Convergence of Algorithm 1 (method paper), {_SENSOR[sensor]} data (Figs. 1, 2)"
                 f"\n{_source_line(samples)}\n{sub}", fontsize=10)
    ax.set_xlabel("iteration")
    ax.set_ylabel("penalty J(x) of eq. 11 (dimensionless)")
    ax.set_title("J is computed on the data scaled to unit field magnitude (its floor is about "
                 "N sigma^2, not 0)", fontsize=8)
    ax.set_yscale("log")
    if run.ok:
        J, _ = run.traces()
        it = np.arange(len(J))
        state = "converged" if run.cal.converged else "not converged"
        ax.plot(it, J, color=_PAPER, lw=1.6,
                label=f"J, paper: {run.cal.iterations} iterations, {state} "
                      f"({run.cal.stop_reason})")
        ax.plot([it[-1]], [J[-1]], "o", color=_PAPER, ms=5,
                label=f"final J = {J[-1]:.4g} (start {J[0]:.4g})")
        ax.legend(loc="upper right", fontsize=8)
    else:
        _failed_panel(ax, run)
    ax.grid(True, which="both", alpha=0.3)
    return fig


def _comparison_figure(paper: DescentRun, quartic: DescentRun, sensor: str, samples,
                       n_used: int) -> "Figure":
    fig = _figure(figsize=(11, 4.8))
    ax_it, ax_t = fig.subplots(1, 2, sharey=True)
    n = samples.data.shape[0]
    sub = (f"all {n} readings" if n_used == n else f"{n_used} of {n} readings, evenly spaced")
    fig.suptitle("paper (descent on J, eq. 11) vs quartic (descent on J0, eq. 7), each evaluated "
                 f"with J and J0 (Fig. 3), {_SENSOR[sensor]} data\n{_source_line(samples)}; {sub}",
                 fontsize=10)
    scale_ms = 1000.0
    longest = max([r.cal.elapsed_s for r in (paper, quartic) if r.ok] or [1.0])
    if longest >= 2.0:
        scale_ms, t_unit = 1.0, "s"
    else:
        t_unit = "ms"
    styles = {"paper": _PAPER, "quartic": _QUARTIC}
    for run in (paper, quartic):
        if not run.ok:
            _failed_panel(ax_it if run.method == "paper" else ax_t, run)
            continue
        J, J0 = run.traces()
        it = np.arange(len(J))
        dt = run.seconds_per_iteration() * scale_ms
        own = "J" if run.method == "paper" else "J0"
        tag = (f"{run.method} ({run.cal.iterations} it, {run.cal.elapsed_s * 1000:.0f} ms"
               f"{'' if run.cal.converged else ', not converged'})")
        for values, name in ((J, "J"), (J0, "J0")):
            if values is None:
                continue
            ls = "-" if name == own else "--"
            label = f"{name} of {tag}"
            ax_it.plot(it, values, ls, color=styles[run.method], lw=1.4, label=label)
            ax_t.plot(it * dt, values, ls, color=styles[run.method], lw=1.4, label=label)
    for ax in (ax_it, ax_t):
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    # symlog: linear over the first iteration, logarithmic after, starting at 0
    ax_it.set_xscale("symlog", linthresh=1.0)
    ax_it.set_xlim(left=0)
    dts = [r.seconds_per_iteration() * scale_ms for r in (paper, quartic) if r.ok]
    lt = min(dts) if dts and min(dts) > 0 else 1e-3
    ax_t.set_xscale("symlog", linthresh=10.0 ** np.ceil(np.log10(lt)))  # a power of ten
    ax_t.set_xlim(left=0)
    ax_it.set_xlabel("iteration (linear up to 1, log scale after)")
    ax_t.set_xlabel(f"time [{t_unit}] = wall time of the run spread evenly over its iterations")
    ax_it.set_ylabel("penalty J or J0 (dimensionless)")
    ax_it.legend(loc="upper right", fontsize=7.5, title="solid: the cost a run minimizes",
                 title_fontsize=7.5)
    ax_t.legend(loc="upper right", fontsize=7.5)
    ax_it.set_title("against iteration (x: linear from 0 to 1, log after)", fontsize=9)
    ax_t.set_title("against time (x: linear near 0, log after); costs on data scaled to unit "
                   "field", fontsize=9)
    return fig


def _magnitude_figure(cal, samples, sensor: str) -> "Figure":
    y = samples.data
    mag = np.linalg.norm(y, axis=1)
    before = mag / mag.mean()
    after = np.linalg.norm(np.asarray(cal.apply(y), dtype=float), axis=1) / float(cal.field)
    rms_b = float(np.sqrt(np.mean((before - 1.0) ** 2)))
    rms_a = float(np.sqrt(np.mean((after - 1.0) ** 2)))
    fig = _figure(figsize=(9, 4.6))
    ax = fig.add_subplot()
    fig.suptitle(f"Normalized magnitude before and after calibration (method {cal.method}), "
                 f"{_SENSOR[sensor]} data (Figs. 4, 5)\n{_source_line(samples)}; "
                 f"{y.shape[0]} readings", fontsize=10)
    k = np.arange(y.shape[0])
    lw = 0.5 if y.shape[0] > 3000 else 0.9
    ax.plot(k, before, color=_BEFORE, lw=lw,
            label=f"before: |raw| / mean|raw|  (RMS deviation from 1: {100 * rms_b:.2f} %)")
    ax.plot(k, after, color=_AFTER, lw=lw,
            label=f"after: |calibrated| / field  (RMS deviation from 1: {100 * rms_a:.2f} %)")
    ax.axhline(1.0, color="k", lw=0.8, ls=":", label="1 (the field magnitude)")
    ax.set_xlabel("reading number (order in the file)")
    ax.set_ylabel("normalized magnitude (dimensionless)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8)
    return fig


def _projections_figure(cal, samples, sensor: str) -> "Figure":
    y = samples.data
    # "Before" uses no fitted calibration: the cloud is moved to the middle of each axis'
    # range, (max + min) / 2, and divided by the mean distance from that point, so that
    # the shape of the raw cloud (scale factors, soft iron, cross-coupling) is seen at the
    # scale of the unit circle. The offset removed this way is only a rough one.
    center = 0.5 * (y.max(axis=0) + y.min(axis=0))
    before = (y - center) / np.linalg.norm(y - center, axis=1).mean()
    after = np.asarray(cal.apply(y), dtype=float) / float(cal.field)
    idx = subsample_indices(y.shape[0], MAX_SCATTER)
    drawn = ("" if len(idx) == y.shape[0] else
             f"; {len(idx)} of {y.shape[0]} readings drawn, evenly spaced")
    lim = 1.15 * max(1.0, float(np.abs(before).max()), float(np.abs(after).max()))
    lim = min(lim, 3.0)  # wild outliers fall off the panel rather than shrinking the cloud
    fig = _figure(figsize=(10.5, 7.6))
    axes = fig.subplots(2, 3)
    names = samples.names
    fig.suptitle(f"Point cloud before and after calibration (method {cal.method}), "
                 f"{_SENSOR[sensor]} data\n{_source_line(samples)}{drawn}\n"
                 "Projections of the 3-D cloud: readings on the unit sphere fill the unit disk, "
                 "and a well-calibrated cloud's outline is the unit circle.", fontsize=9.5)
    theta = np.linspace(0, 2 * np.pi, 361)
    c_txt = ", ".join(f"{v:.4g}" for v in center)
    rows = (
        (f"before: (raw - c) / mean|raw - c|,\nc = mid-range of each axis = ({c_txt})",
         before, _BEFORE, lambda n: f"({n} - c) / mean|raw - c|"),
        (f"after: calibrated / field (field = {float(cal.field):g})",
         after, _AFTER, lambda n: f"{n} calibrated / field"),
    )
    rejected = np.flatnonzero(cal.rejected_mask(y))  # the robust solver's weight-0 readings, marked
    for r, (title, pts, color, label) in enumerate(rows):
        for c, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
            ax = axes[r, c]
            ax.plot(pts[idx, i], pts[idx, j], ".", ms=1.5, color=color, alpha=0.5,
                    label="readings")
            if rejected.size:
                ax.plot(pts[rejected, i], pts[rejected, j], "x", ms=3, color="#d62728",
                        label=f"rejected ({rejected.size})")
            ax.plot(np.cos(theta), np.sin(theta), "k-", lw=0.9, label="unit circle")
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
            ax.grid(True, alpha=0.3)
            ax.set_xlabel(f"{label(names[i])} (dimensionless)", fontsize=7.5)
            ax.set_ylabel(f"{label(names[j])} (dimensionless)", fontsize=7.5)
            ax.tick_params(labelsize=7)
            plane = ("xy", "xz", "yz")[c]
            ax.set_title(f"{plane} projection" if c else f"{title}\n{plane} projection",
                         fontsize=8, loc="left" if c == 0 else "center")
            if c == 2:
                ax.legend(loc="upper right", fontsize=7, markerscale=5)
    return fig


def _coverage_figure(cal, samples, sensor: str) -> "Figure":
    """The calibrated directions on a longitude / sin(latitude) map (equal-area: every cell of
    the core's 106-cell partition has the same area here), cells with a reading shaded."""
    out = np.asarray(cal.apply(samples.data), dtype=float)
    norms = np.linalg.norm(out, axis=1)
    u = np.ascontiguousarray(out[norms > 0] / norms[norms > 0, None])
    hit = np.zeros(_trical.COVERAGE_CELLS, dtype=bool)
    hit[np.frombuffer(_trical.coverage_cells(u), dtype=np.uint8)] = True
    lon = np.linspace(-np.pi, np.pi, 721)
    z = np.linspace(-1, 1, 361)
    L, Z = np.meshgrid(lon, z)
    R = np.sqrt(1 - Z * Z)
    grid = np.ascontiguousarray(np.stack([R * np.cos(L), R * np.sin(L), Z], axis=-1).reshape(-1, 3))
    cells = np.frombuffer(_trical.coverage_cells(grid), dtype=np.uint8).reshape(Z.shape)
    fig = _figure(figsize=(10.5, 5.6))
    ax = fig.subplots()
    ax.pcolormesh(np.degrees(lon), z, hit[cells].astype(float), cmap="Greens", vmin=-0.2, vmax=2.5,
                  shading="auto")
    edges = np.zeros(cells.shape, dtype=bool)  # cell boundaries, one grid step wide
    edges[1:, :] |= cells[1:, :] != cells[:-1, :]
    edges[:, 1:] |= cells[:, 1:] != cells[:, :-1]
    ax.contour(np.degrees(lon), z, edges.astype(float), levels=[0.5], colors="0.6", linewidths=0.4)
    idx = subsample_indices(u.shape[0], MAX_SCATTER)
    ax.plot(np.degrees(np.arctan2(u[idx, 1], u[idx, 0])), u[idx, 2], ".", ms=1.5, color="k", alpha=0.5,
            label="calibrated directions")
    cov = cal.coverage or {}
    if cov.get("missing"):
        g = np.asarray(cov["gap_direction"])
        ax.plot(np.degrees(np.arctan2(g[1], g[0])), g[2], "x", ms=14, mew=2.5, color="#d62728",
                label=f"emptiest region: {cov['missing']}")
    ax.set_xlim(-180, 180)
    ax.set_ylim(-1, 1)
    ax.set_xlabel("longitude of the calibrated direction, atan2(y, x) (degrees)")
    ax.set_ylabel("z of the calibrated unit direction (= sin latitude)")
    ax.legend(loc="lower left", fontsize=8)
    what = ("the direction the sensor's axes saw 'up'" if sensor == "accel"
            else "the field's direction in the sensor's frame")
    fig.suptitle(f"Coverage: {100 * cov.get('fraction', 0):.0f} % of the {cov.get('cells', 106)} equal-area cells "
                 f"hold a reading (shaded); verdict {cal.verdict or 'not recorded'}, model {cal.model}\n"
                 f"{_source_line(samples)}\nEach point is {what}; an even, complete shading "
                 "determines every parameter.", fontsize=9.5)
    return fig


def _residuals_figure(cal, samples, sensor: str) -> "Figure":
    """Histogram of |calibrated| / field - 1 against the normal of the same RMS (log scale):
    outliers show as a heavy tail."""
    r = np.linalg.norm(np.asarray(cal.apply(samples.data), dtype=float), axis=1) / float(cal.field) - 1
    out = cal.rejected_mask(samples.data)  # what the robust solver gave weight 0 (C: trical_rejected)
    rms = float(np.sqrt(np.mean(r[~out] ** 2))) if (~out).any() else 0.0
    fig = _figure(figsize=(9, 5))
    ax = fig.subplots()
    lim = max(6 * rms, float(np.abs(r).max()), 1e-9)  # noise-free data: a narrow, not empty, range
    bins = np.linspace(-lim, lim, 121)
    ax.hist(100 * r[~out], bins=100 * bins, color=_AFTER, alpha=0.8, label="readings")
    if out.any():
        ax.hist(100 * r[out], bins=100 * bins, color="#d62728", alpha=0.8, label=f"rejected ({int(out.sum())})")
    x = np.linspace(-lim, lim, 400)
    width = bins[1] - bins[0]
    if rms > 0:
        ax.plot(100 * x, int((~out).sum()) * width * np.exp(-0.5 * (x / rms) ** 2) / (rms * np.sqrt(2 * np.pi)), "k-",
                lw=1, label=f"normal, RMS {100 * rms:.3g} %")
    ax.set_yscale("log")
    ax.set_ylim(bottom=0.5)
    ax.set_xlabel("residual |calibrated| / field - 1 (%)")
    ax.set_ylabel("readings per bin")
    ax.legend(fontsize=8)
    kurt = float(cal.metrics.get("residual_kurtosis", float("nan")))
    # The robust solver (README, "Robustness") gave these readings weight 0: the kurtosis is of the others.
    rejected = (f"; {cal.rejected} readings rejected (weight 0, in the tails; kurtosis of the others)"
                if cal.rejected else "")
    fig.suptitle(f"Residuals of the calibration (method {cal.method}, model {cal.model}): kurtosis {kurt:.3g} "
                 f"(normal noise: 3; a heavy tail means disturbed readings){rejected}\n{_source_line(samples)}",
                 fontsize=9.5)
    return fig


def build_report(samples, cal, *, sensor: str, canonical: str = "symmetric",
                 descent_samples: int = 1000, summary: str = "", paper: bool = False) -> Report:
    """Draw the figures of a calibration: magnitude, projections, coverage, residuals; with
    paper=True also run paper and quartic on (a subsample of) the readings for the paper's
    convergence figures (Figs. 1-3).

    ``samples`` is a :class:`trical.io.Readings`; ``cal`` the calibration of all readings by
    the method of the user's choice (every figure but the paper's shows it).
    """
    data = samples.data
    figures = {
        "magnitude.png": _magnitude_figure(cal, samples, sensor),
        "projections.png": _projections_figure(cal, samples, sensor),
        "coverage.png": _coverage_figure(cal, samples, sensor),
        "residuals.png": _residuals_figure(cal, samples, sensor),
    }
    lines = [summary] if summary else []
    if not paper:
        lines.append("  files: magnitude.png (Figs. 4, 5), projections.png, coverage.png, residuals.png, "
                     "params.json, summary.txt (--paper-figures adds the paper's Figs. 1-3)")
        return Report(figures, "\n".join(lines), [])
    idx = subsample_indices(data.shape[0], descent_samples)
    sub = np.ascontiguousarray(data[idx])
    descent = _run_descent(sub, sensor, "paper", canonical)
    quartic = _run_descent(sub, sensor, "quartic", canonical)
    figures["convergence.png"] = _convergence_figure(descent, sensor, samples, len(idx))
    figures["comparison.png"] = _comparison_figure(descent, quartic, sensor, samples, len(idx))
    warnings = [f"{r.method} failed on the {len(idx)} readings of the convergence figures: {r.error}"
                for r in (descent, quartic) if not r.ok]
    used = (f"all {len(idx)} readings" if len(idx) == data.shape[0]
            else f"{len(idx)} of {data.shape[0]} readings, evenly spaced")
    lines.append(f"  convergence figures ({used}):")
    for run in (descent, quartic):
        if run.ok:
            c = run.cal
            J, J0 = run.traces()
            lines.append(
                f"    {run.method:8s} {c.iterations:6d} iterations, {1000 * c.elapsed_s:8.1f} ms, "
                f"{'converged' if c.converged else 'NOT converged'} ({c.stop_reason}); final "
                f"J {J[-1]:.4g}, J0 {J0[-1]:.4g}; magnitude error on them "
                f"{100 * float(c.metrics['magnitude_rms_after']):.3g} %")
        else:
            lines.append(f"    {run.method:8s} failed: {run.error}")
    lines.append("  files: magnitude.png (Figs. 4, 5), projections.png, coverage.png, residuals.png, "
                 "convergence.png (Figs. 1, 2), comparison.png (Fig. 3), params.json, summary.txt")
    return Report(figures, "\n".join(lines), warnings)
