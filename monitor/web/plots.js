// Small canvas plots: the yield over simulated time (a step line, the
// maximum dashed) and a histogram on logarithmic bins. Each draws in one
// pass over its arrays.

function fit(canvas) {
  const d = window.devicePixelRatio || 1;
  const w = Math.round(canvas.clientWidth * d), h = Math.round(canvas.clientHeight * d);
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const ctx = canvas.getContext('2d');
  ctx.setTransform(d, 0, 0, d, 0, 0);
  return { ctx, w: w / d, h: h / d };
}

export function seconds(s) {
  if (!Number.isFinite(s)) return '–';
  if (s === 0) return '0';
  const a = Math.abs(s);
  if (a >= 3600) return `${(s / 3600).toFixed(a >= 36000 ? 0 : 1)} h`;
  if (a >= 100) return `${s.toFixed(0)} s`;
  if (a >= 1) return `${s.toFixed(2)} s`;
  if (a >= 1e-3) return `${(s * 1e3).toFixed(a >= 0.1 ? 0 : 1)} ms`;
  return `${(s * 1e6).toFixed(0)} µs`;
}

// marks: simulated times drawn as thin vertical lines (the interventions).
export function drawYield(canvas, points, now, max, marks = []) {
  const { ctx, w, h } = fit(canvas);
  const L = 28, B = 16, T = 6, R = 6;
  ctx.clearRect(0, 0, w, h);
  const t0 = points.length ? points[0][0] : 0, t1 = Math.max(now, t0 + 1e-9);
  const top = Math.max(1, max, ...points.map((p) => p[1]));
  const X = (t) => L + (t - t0) / (t1 - t0) * (w - L - R), Y = (y) => h - B - y / top * (h - B - T);
  ctx.strokeStyle = '#2d3846'; ctx.lineWidth = 1;
  ctx.strokeRect(L, T, w - L - R, h - B - T);
  ctx.fillStyle = '#7f8b99'; ctx.font = '10px system-ui';
  ctx.fillText(String(top), 4, T + 8); ctx.fillText('0', 4, h - B);
  ctx.fillText(seconds(t0), L, h - 3);
  const end = seconds(t1); ctx.fillText(end, w - R - ctx.measureText(end).width, h - 3);
  if (max > 0) {
    ctx.setLineDash([4, 3]); ctx.strokeStyle = '#f0b429';
    ctx.beginPath(); ctx.moveTo(L, Y(max)); ctx.lineTo(w - R, Y(max)); ctx.stroke(); ctx.setLineDash([]);
  }
  ctx.strokeStyle = '#b48ead'; ctx.lineWidth = 1;
  for (const t of marks) {
    if (t < t0 || t > t1) continue;
    ctx.beginPath(); ctx.moveTo(X(t), T); ctx.lineTo(X(t), h - B); ctx.stroke();
  }
  ctx.strokeStyle = '#57ab5a'; ctx.lineWidth = 1.5;
  ctx.beginPath();
  let last = 0;
  points.forEach(([t, y], k) => {
    if (k === 0) ctx.moveTo(X(t), Y(y)); else { ctx.lineTo(X(t), Y(last)); ctx.lineTo(X(t), Y(y)); }
    last = y;
  });
  if (points.length) ctx.lineTo(X(t1), Y(last));
  ctx.stroke();
}

// h: {edges, counts} with counts[0] the zero bin and the last the overflow.
export function drawHistogram(canvas, h, colour = '#6ca0dc') {
  const { ctx, w, h: H } = fit(canvas);
  ctx.clearRect(0, 0, w, H);
  if (!h || !h.counts?.length) return;
  const L = 6, B = 16, T = 6;
  const n = h.counts.length, top = Math.max(1, ...h.counts);
  const bw = (w - 2 * L) / n;
  ctx.fillStyle = colour;
  h.counts.forEach((c, i) => {
    const bh = c / top * (H - B - T);
    ctx.fillRect(L + i * bw + 0.5, H - B - bh, Math.max(1, bw - 1), bh);
  });
  ctx.fillStyle = '#7f8b99'; ctx.font = '10px system-ui';
  ctx.fillText('0', L, H - 3);
  for (let i = 4; i < n - 1; i += 8) ctx.fillText(seconds(h.edges[i - 1]), L + i * bw, H - 3);
}
