// The tank view: the tank, every robot as its square at its pose with its
// latched connectors, the bonds, colour by sub-assembly or by label, lost
// robots greyed, the flow field on demand. One canvas, one pass over the
// typed arrays a frame; robots are batched by colour (one path a colour),
// never an object per robot. Wheel zooms, drag pans, double-click resets.

import { LOST, SEEN, HAS_POSE, IN_TARGET } from './frames.js';
import { colourOf, GREY, LOST_GREY, UNSEEN } from './colours.js';

export class TankView {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d', { alpha: false });
    this.zoom = 1; this.panX = 0; this.panY = 0;
    this.selected = -1;
    this.colourBy = 'assembly';
    this.showFlow = false;
    this.timing = { robotsMs: 0, bondsMs: 0 };  // summed, for benchmarks
    this.#listen();
  }

  // World metres to canvas pixels.
  #transform(state) {
    const w = this.canvas.width, h = this.canvas.height;
    const radius = state.hello?.tank?.radius_m ?? 0.6;
    const s = Math.min(w, h) / (2 * radius * 1.06) * this.zoom;
    return { s, cx: w / 2 + this.panX, cy: h / 2 + this.panY };
  }

  screenPos(state, i) {
    const t = this.#transform(state), r = state.robots;
    const d = window.devicePixelRatio || 1;
    return [(t.cx + r.x[i] * t.s) / d, (t.cy - r.y[i] * t.s) / d];
  }

  // The robot under a point (CSS pixels of the canvas), or -1.
  robotAt(state, px, py) {
    const d = window.devicePixelRatio || 1, t = this.#transform(state), r = state.robots;
    const x = (px * d - t.cx) / t.s, y = -(py * d - t.cy) / t.s;
    const reach = Math.max((state.hello?.tank?.module_side_m ?? 0.035) * 0.75, 6 / t.s);
    let best = -1, bestD = reach * reach;
    for (let i = 0; i < r.count; i++) {
      if (!(r.flags[i] & HAS_POSE)) continue;
      const dx = r.x[i] - x, dy = r.y[i] - y, dd = dx * dx + dy * dy;
      if (dd < bestD) { bestD = dd; best = i; }
    }
    return best;
  }

  draw(state) {
    const { ctx, canvas } = this;
    const t = this.#transform(state);
    ctx.fillStyle = '#0b1015';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    const radius = state.hello?.tank?.radius_m ?? 0.6;
    ctx.strokeStyle = '#3d5a73';
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.arc(t.cx, t.cy, radius * t.s, 0, 2 * Math.PI);
    ctx.stroke();
    if (this.showFlow) this.#drawFlow(state, t);
    const t0 = performance.now();
    this.#drawRobots(state, t);
    const t1 = performance.now();
    this.#drawBonds(state, t);
    this.timing.robotsMs += t1 - t0;
    this.timing.bondsMs += performance.now() - t1;
  }

  #drawFlow(state, t) {
    const flow = state.hello?.flow;
    if (!flow) return;
    const { ctx } = this;
    const len = flow.cell_m * 0.8 / 0.3;  // 0.3 m/s draws as 80 % of a cell
    ctx.strokeStyle = 'rgba(90, 140, 190, 0.55)';
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (const [x, y, u, v] of flow.arrows) {
      const x0 = t.cx + x * t.s, y0 = t.cy - y * t.s;
      const x1 = x0 + u * len * t.s, y1 = y0 - v * len * t.s;
      ctx.moveTo(x0, y0); ctx.lineTo(x1, y1);
      const a = Math.atan2(y1 - y0, x1 - x0);
      ctx.moveTo(x1, y1); ctx.lineTo(x1 - 4 * Math.cos(a - 0.5), y1 - 4 * Math.sin(a - 0.5));
      ctx.moveTo(x1, y1); ctx.lineTo(x1 - 4 * Math.cos(a + 0.5), y1 - 4 * Math.sin(a + 0.5));
    }
    ctx.stroke();
  }

  #drawRobots(state, t) {
    const { ctx } = this, r = state.robots;
    const n = state.hello?.connectors ?? 4;
    const half = (state.hello?.tank?.module_side_m ?? 0.035) / 2 * t.s;
    const paths = new Map();  // colour -> Path2D
    const targets = new Path2D(), ticks = new Path2D();
    const detail = half > 3;  // connectors only when a robot is a few pixels wide
    for (let i = 0; i < r.count; i++) {
      const f = r.flags[i];
      if (!(f & HAS_POSE)) continue;
      const colour = f & LOST ? LOST_GREY : !(f & SEEN) ? UNSEEN : colourOf(state, this.colourBy, i);
      let p = paths.get(colour);
      if (!p) { p = new Path2D(); paths.set(colour, p); }
      const x = t.cx + r.x[i] * t.s, y = t.cy - r.y[i] * t.s;
      if (half < 1.5) {
        // A robot a pixel or two wide: its turn does not show; a square is
        // an order of magnitude cheaper to fill than a turned one.
        const h = Math.max(half, 0.6);
        p.rect(x - h, y - h, 2 * h, 2 * h);
        if (f & IN_TARGET) targets.rect(x - h, y - h, 2 * h, 2 * h);
        continue;
      }
      // The square's corners, turned by yaw (screen y points down).
      const c = Math.cos(r.yaw[i]) * half, s = Math.sin(r.yaw[i]) * half;
      p.moveTo(x + c - s, y - (s + c));
      p.lineTo(x - c - s, y - (-s + c));
      p.lineTo(x - c + s, y - (-s - c));
      p.lineTo(x + c + s, y - (s - c));
      p.closePath();
      if (f & IN_TARGET) {
        targets.moveTo(x + c - s, y - (s + c));
        targets.lineTo(x - c - s, y - (-s + c));
        targets.lineTo(x - c + s, y - (-s - c));
        targets.lineTo(x + c + s, y - (s - c));
        targets.closePath();
      }
      if (detail && r.latched[i]) {
        for (let k = 1; k <= n; k++) {
          if (!(r.latched[i] & (1 << (k - 1)))) continue;
          const a = r.yaw[i] + (k - 1) * 2 * Math.PI / n;
          const ex = x + Math.cos(a) * half, ey = y - Math.sin(a) * half;
          ticks.moveTo(ex, ey);
          ticks.lineTo(ex - Math.cos(a) * half * 0.45, ey + Math.sin(a) * half * 0.45);
        }
      }
    }
    for (const [colour, p] of paths) { ctx.fillStyle = colour; ctx.fill(p); }
    ctx.strokeStyle = '#f0b429';
    ctx.lineWidth = detail ? 2 : 1;
    ctx.stroke(targets);
    if (detail) { ctx.strokeStyle = '#ffffff'; ctx.lineWidth = 1.5; ctx.stroke(ticks); }
    if (this.selected >= 0 && this.selected < r.count && (r.flags[this.selected] & HAS_POSE)) {
      const x = t.cx + r.x[this.selected] * t.s, y = t.cy - r.y[this.selected] * t.s;
      ctx.strokeStyle = '#ffffff';
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.arc(x, y, Math.max(half * 2, 8), 0, 2 * Math.PI);
      ctx.stroke();
    }
  }

  // Bonds as lines between the two robots' centres (from the sub-assemblies).
  #drawBonds(state, t) {
    const { ctx } = this, r = state.robots;
    const p = new Path2D();
    for (const a of state.assemblies.list) {
      for (const [m, , q] of a.bonds) {
        if (m >= r.count || q >= r.count) continue;
        p.moveTo(t.cx + r.x[m] * t.s, t.cy - r.y[m] * t.s);
        p.lineTo(t.cx + r.x[q] * t.s, t.cy - r.y[q] * t.s);
      }
    }
    ctx.strokeStyle = 'rgba(255, 255, 255, 0.7)';
    ctx.lineWidth = 1;
    ctx.stroke(p);
  }

  #listen() {
    const c = this.canvas;
    let drag = null;
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      const d = window.devicePixelRatio || 1, k = Math.exp(-e.deltaY * 0.0015);
      const mx = e.offsetX * d - c.width / 2, my = e.offsetY * d - c.height / 2;
      this.panX = mx - (mx - this.panX) * k;
      this.panY = my - (my - this.panY) * k;
      this.zoom *= k;
    }, { passive: false });
    c.addEventListener('mousedown', (e) => { drag = { x: e.offsetX, y: e.offsetY, moved: false }; });
    c.addEventListener('mousemove', (e) => {
      if (!drag) return;
      const d = window.devicePixelRatio || 1;
      if (Math.abs(e.offsetX - drag.x) + Math.abs(e.offsetY - drag.y) > 3) drag.moved = true;
      if (drag.moved) {
        this.panX += (e.offsetX - drag.x) * d; this.panY += (e.offsetY - drag.y) * d;
        drag.x = e.offsetX; drag.y = e.offsetY;
      }
    });
    c.addEventListener('mouseup', () => { this.dragged = drag?.moved ?? false; drag = null; });
    c.addEventListener('dblclick', () => { this.zoom = 1; this.panX = 0; this.panY = 0; });
  }
}

export { GREY };
