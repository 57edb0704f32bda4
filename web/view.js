// The 3-D view of the live capture: the held readings' calibrated directions on the unit sphere and the
// core's 106 equal-area coverage cells (src/coverage.c: each drawn at its centre, filled once a direction
// falls in it, the cell found by the core), turned with the mouse or the arrow keys. Two hemispheres
// side by side: seen from the front (+x toward the viewer, after the turn) and from the back.
export const HIT = [46, 125, 50];     // a cell holding a reading
export const EMPTY = [200, 200, 200]; // a cell without one
const POINT = [21, 101, 192];

export class SphereView {
  constructor(canvas, core) {
    this.canvas = canvas; this.core = core;
    this.yaw = 0.6; this.pitch = 0.35;
    this.centers = [];
    for (let c = 0; c < core.names.coverage_cells; c++) this.centers.push(core.coverageCenter(c));
    this.dirs = []; this.hit = new Set();
    canvas.addEventListener("keydown", (e) => {
      const step = 0.15;
      if (e.key === "ArrowLeft") this.yaw -= step;
      else if (e.key === "ArrowRight") this.yaw += step;
      else if (e.key === "ArrowUp") this.pitch -= step;
      else if (e.key === "ArrowDown") this.pitch += step;
      else return;
      e.preventDefault();
      this.draw();
    });
    let drag = null;
    canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; });
    window.addEventListener("pointerup", () => { drag = null; });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      this.yaw += (e.clientX - drag[0]) * 0.01; this.pitch += (e.clientY - drag[1]) * 0.01;
      drag = [e.clientX, e.clientY];
      this.draw();
    });
    this.draw();
  }

  set(dirs) {
    this.dirs = dirs;
    this.hit = new Set(dirs.map((u) => this.core.coverageCell(u)));
    this.draw();
  }

  // view coordinates of a unit vector: [right, up, toward the viewer]
  project(u) {
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw), cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    const x1 = cy * u[0] - sy * u[1], y1 = sy * u[0] + cy * u[1], z1 = u[2];
    return [y1, cp * z1 - sp * x1, sp * z1 + cp * x1];
  }

  draw() {
    const c = this.canvas, g = c.getContext("2d");
    const w = c.width, h = c.height;
    g.fillStyle = "#ffffff";
    g.fillRect(0, 0, w, h);
    const r = Math.min(w / 4, h / 2) - 12;
    const disc = [[w / 4, h / 2, 1], [3 * w / 4, h / 2, -1]];
    const rgb = (a) => `rgb(${a[0]},${a[1]},${a[2]})`;
    g.font = "12px sans-serif";
    g.textAlign = "center";
    for (const [cx, cy, side] of disc) {
      g.strokeStyle = "#555";
      g.lineWidth = 1;
      g.beginPath(); g.arc(cx, cy, r, 0, 2 * Math.PI); g.stroke();
      g.fillStyle = "#333";
      g.fillText(side > 0 ? "front" : "back", cx, h - 2);
      const cellR = r * 0.17;
      this.centers.forEach((u, k) => {
        const p = this.project(u);
        if (p[2] * side < 0) return;
        const sx = cx + side * p[0] * r, sy = cy - p[1] * r;
        const squash = Math.max(Math.abs(p[2]), 0.15);
        g.beginPath();
        g.ellipse(sx, sy, cellR * (side > 0 ? 1 : 1) * Math.sqrt(squash), cellR * Math.sqrt(squash), Math.atan2(-p[1], side * p[0]), 0, 2 * Math.PI);
        if (this.hit.has(k)) { g.fillStyle = rgb(HIT); g.fill(); } else { g.strokeStyle = rgb(EMPTY); g.stroke(); }
      });
      g.fillStyle = rgb(POINT);
      for (const u of this.dirs) {
        const p = this.project(u);
        if (p[2] * side < 0) continue;
        g.fillRect(cx + side * p[0] * r - 1, cy - p[1] * r - 1, 2, 2);
      }
      // the sensor's axes
      for (const [v, name] of [[[1, 0, 0], "x"], [[0, 1, 0], "y"], [[0, 0, 1], "z"]]) {
        const p = this.project(v);
        if (p[2] * side < 0) continue;
        g.fillStyle = "#000";
        g.fillText("+" + name, cx + side * p[0] * (r + 8), cy - p[1] * (r + 8) + 4);
      }
    }
  }
}
