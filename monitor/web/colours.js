// Colours of robots, from a small palette (so that the views batch their
// drawing by colour): a sub-assembly's colour comes from its key, a label's
// from its control state; free modules and lost robots are greys.

export const GREY = '#5b6b7c', LOST_GREY = '#30363d', UNSEEN = '#1d252e';

const HUES = 24;
const PALETTE = Array.from({ length: HUES }, (_, k) => `hsl(${(k * 360 / HUES + 12) % 360} 70% 58%)`);

function bucket(v) {
  // A multiplicative hash spreads neighbouring keys over the palette.
  return Math.imul(v + 1, 2654435761) >>> 0;
}

export function colourOfKey(key) { return PALETTE[bucket(key) % HUES]; }

export function colourOf(state, by, i) {
  const r = state.robots;
  if (by === 'label') return r.labelA[i] === 0 ? GREY : colourOfKey(r.labelA[i] * 7919);
  return r.bonded[i] === 0 && r.assembly[i] === i ? GREY : colourOfKey(r.assembly[i]);
}
