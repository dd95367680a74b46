// Interventions from the page (docs/interventions.md): the robots (a
// clicked robot's sub-assembly, or typed ids and ranges), an action and, for
// a link, its new delay; sent to the monitor, which checks and signs it for
// the world. What the world did comes back on the faults and interventions
// list; what the monitor said of the request, beside the button.

// Ids as ranges: [0,1,2,5] -> "0-2,5".
export function rangesOf(ids) {
  const sorted = [...new Set(ids)].sort((a, b) => a - b);
  const parts = [];
  for (let k = 0; k < sorted.length;) {
    let j = k;
    while (j + 1 < sorted.length && sorted[j + 1] === sorted[j] + 1) j++;
    parts.push(j > k ? `${sorted[k]}-${sorted[j]}` : String(sorted[k]));
    k = j + 1;
  }
  return parts.join(',');
}

export class Intervene {
  constructor(send) {
    this.send = send;
    this.robots = document.getElementById('iv-robots');
    this.action = document.getElementById('iv-action');
    this.delay = document.getElementById('iv-delay');
    this.apply = document.getElementById('iv-apply');
    this.note = document.getElementById('iv-note');
    this.filledFor = -1;
    this.action.addEventListener('change', () => { this.delay.hidden = this.action.value !== 'link'; });
    this.apply.addEventListener('click', () => this.#apply());
  }

  #apply() {
    const robots = this.robots.value.trim(), action = this.action.value, delay = this.delay.value.trim();
    if (action === 'kill' && !robots) { this.note.textContent = 'a kill names its robots'; return; }
    if (action === 'link' && !delay) { this.note.textContent = 'a link change needs a delay (e.g. const:2)'; return; }
    if (action === 'kill' && !window.confirm(`Kill the processes of robots ${robots}?`)) return;
    this.note.textContent = 'sending…';
    this.send({ op: 'intervene', robots, action, ...(action === 'link' ? { delay } : {}) });
  }

  // A robot clicked: its sub-assembly becomes the robots (once per click).
  fill(state, robot) {
    if (robot === this.filledFor) return;
    this.filledFor = robot;
    if (robot < 0 || robot >= state.robots.count) return;
    const key = state.robots.assembly[robot], ids = [];
    for (let i = 0; i < state.robots.count; i++) if (state.robots.assembly[i] === key) ids.push(i);
    this.robots.value = rangesOf(ids);
  }

  update(state, connected) {
    const replay = !!state.run?.replay, allowed = state.hello?.controls !== false;
    document.getElementById('intervene').hidden = replay || !allowed;
    const s = state.run?.state;
    this.apply.disabled = !(connected && state.hello && (s === 'running' || s === 'paused'));
    const notice = state.run?.monitor?.notice;
    if (notice && notice !== this.lastNotice) this.note.textContent = notice;
    this.lastNotice = notice;
  }
}
