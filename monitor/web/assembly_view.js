// The well-mixed view (no poses): every sub-assembly drawn from its bond
// layout, grouped by shape (largest first), finished targets outlined in
// gold; free modules as a pool of small squares below. One canvas; the
// screen position of each robot drawn is kept for clicks and tests.

import { LOST, SEEN } from './frames.js';
import { colourOf, GREY, LOST_GREY, UNSEEN } from './colours.js';

export class AssemblyView {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d', { alpha: false });
    this.selected = -1;
    this.colourBy = 'assembly';
    this.pos = new Map();  // robot -> [x, y, half] in canvas pixels
    this.timing = { robotsMs: 0, bondsMs: 0 };  // summed, for benchmarks
  }

  screenPos(state, i) {
    const p = this.pos.get(i), d = window.devicePixelRatio || 1;
    return p ? [p[0] / d, p[1] / d] : null;
  }

  robotAt(state, px, py) {
    const d = window.devicePixelRatio || 1, x = px * d, y = py * d;
    let best = -1, bestD = Infinity;
    for (const [i, [rx, ry, h]] of this.pos) {
      const dd = (rx - x) ** 2 + (ry - y) ** 2;
      if (dd < bestD && dd <= (h * 1.5) ** 2) { bestD = dd; best = i; }
    }
    return best;
  }

  draw(state) {
    const t0 = performance.now();
    this.#draw(state);
    this.timing.robotsMs += performance.now() - t0;
  }

  #draw(state) {
    const { ctx, canvas } = this;
    const W = canvas.width, H = canvas.height, d = window.devicePixelRatio || 1;
    ctx.fillStyle = '#0b1015';
    ctx.fillRect(0, 0, W, H);
    this.pos.clear();
    const n = state.hello?.connectors ?? 4;
    const groups = new Map();
    for (const a of state.assemblies.list) {
      if (!groups.has(a.shape)) groups.set(a.shape, []);
      groups.get(a.shape).push(a);
    }
    const ordered = [...groups.values()].sort((p, q) => q[0].size - p[0].size || q.length - p.length);
    const count = state.assemblies.list.length;
    // Tiles shrink as sub-assemblies multiply, down to a few pixels a module.
    const tile = Math.max(24 * d, Math.min(140 * d, Math.sqrt((W * H * 0.7) / Math.max(1, count)) * 0.9));
    const fills = new Map(), outline = new Path2D();
    let x = 8 * d, y = 8 * d;
    ctx.font = `${11 * d}px system-ui`;
    ctx.textBaseline = 'top';
    for (const group of ordered) {
      const first = group[0];
      ctx.fillStyle = first.target ? '#f0b429' : '#7f8b99';
      if (x > 8 * d) { x = 8 * d; y += tile + 18 * d; }
      ctx.fillText(`${first.size} modules × ${group.length}${first.target ? ' — target' : ''}`, x, y);
      y += 14 * d;
      for (const a of group) {
        if (x + tile > W - 8 * d) { x = 8 * d; y += tile + 4 * d; }
        if (y > H) break;
        this.#component(state, a, x, y, tile, n, fills, outline);
        x += tile + 4 * d;
      }
    }
    for (const [colour, p] of fills) { ctx.fillStyle = colour; ctx.fill(p); }
    ctx.strokeStyle = '#f0b429'; ctx.lineWidth = 2 * d; ctx.stroke(outline);
    this.#pool(state, y + tile + 18 * d, fills);
    this.#selection();
  }

  #component(state, a, x0, y0, tile, n, fills, outline) {
    let minX = Infinity, maxX = -Infinity, minY = Infinity, maxY = -Infinity;
    for (const [, cx, cy] of a.cells) {
      minX = Math.min(minX, cx); maxX = Math.max(maxX, cx); minY = Math.min(minY, cy); maxY = Math.max(maxY, cy);
    }
    const span = Math.max(maxX - minX, maxY - minY) + 1;
    const unit = tile / span, half = unit * 0.45;
    const ox = x0 + (tile - (maxX - minX + 1) * unit) / 2 + unit / 2 - minX * unit;
    const oy = y0 + (tile - (maxY - minY + 1) * unit) / 2 + unit / 2 + maxY * unit;
    for (const [m, cx, cy, o] of a.cells) {
      const px = ox + cx * unit, py = oy - cy * unit;
      const colour = this.#colour(state, m);
      if (!fills.has(colour)) fills.set(colour, new Path2D());
      const p = fills.get(colour), ang = o * Math.PI / n;
      const c = Math.cos(ang) * half, s = Math.sin(ang) * half;
      p.moveTo(px + c - s, py - (s + c)); p.lineTo(px - c - s, py - (-s + c));
      p.lineTo(px - c + s, py - (-s - c)); p.lineTo(px + c + s, py - (s - c)); p.closePath();
      this.pos.set(m, [px, py, half]);
    }
    if (a.target) outline.rect(x0 - 2, y0 - 2, tile + 4, tile + 4);
  }

  // Free modules: a grid of small squares.
  #pool(state, top, fills) {
    const { ctx, canvas } = this, r = state.robots, d = window.devicePixelRatio || 1;
    const free = [];
    for (let i = 0; i < r.count; i++) if (!this.pos.has(i)) free.push(i);
    ctx.fillStyle = '#7f8b99';
    ctx.fillText(`${free.length} free modules`, 8 * d, top);
    const cell = Math.max(4 * d, Math.min(16 * d, Math.sqrt(canvas.width * Math.max(1, canvas.height - top - 20 * d) / Math.max(1, free.length)) * 0.8));
    const p = new Map();
    let x = 8 * d, y = top + 16 * d;
    for (const i of free) {
      if (x + cell > canvas.width - 8 * d) { x = 8 * d; y += cell; }
      if (y + cell > canvas.height) break;
      const colour = this.#colour(state, i);
      if (!p.has(colour)) p.set(colour, new Path2D());
      p.get(colour).rect(x, y, cell * 0.8, cell * 0.8);
      this.pos.set(i, [x + cell * 0.4, y + cell * 0.4, cell * 0.4]);
      x += cell;
    }
    for (const [colour, path] of p) { ctx.fillStyle = colour; ctx.fill(path); }
  }

  #colour(state, i) {
    const f = state.robots.flags[i];
    if (f & LOST) return LOST_GREY;
    if (!(f & SEEN)) return UNSEEN;
    return colourOf(state, this.colourBy, i) ?? GREY;
  }

  #selection() {
    const p = this.pos.get(this.selected);
    if (!p) return;
    const { ctx } = this;
    ctx.strokeStyle = '#ffffff'; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(p[0], p[1], Math.max(p[2] * 2, 8), 0, 2 * Math.PI); ctx.stroke();
  }
}
