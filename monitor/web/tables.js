// The tables beside and below the view: counts, faults, rules with their
// live firing counts, and robots (a page of them, the selected one first).
// Rows are rebuilt only when what they show changed.

import { BUSY, ENDED, LOST, SEEN, labelText, slotsText } from './frames.js';
import { seconds } from './plots.js';

const ROBOT_ROWS = 60;

function cell(tr, text) {
  const td = document.createElement('td');
  td.textContent = text;
  tr.appendChild(td);
}

export class Tables {
  constructor(onSelect) {
    this.onSelect = onSelect;
    this.counts = document.getElementById('counts');
    this.faults = document.getElementById('faults');
    this.faultCount = document.getElementById('fault-count');
    this.rules = document.querySelector('#rules tbody');
    this.robots = document.querySelector('#robot-table tbody');
    this.page = document.getElementById('robot-page');
    this.filter = document.getElementById('robot-filter');
    this.shownFaults = 0;
    this.ruleKey = '';
    this.robotKey = '';
    this.robots.addEventListener('click', (e) => {
      const tr = e.target.closest('tr');
      if (tr?.dataset.robot) onSelect(Number(tr.dataset.robot));
    });
  }

  reset() {
    this.faults.textContent = '';
    this.shownFaults = 0;
    this.ruleKey = '';
    this.robotKey = '';
  }

  update(state, selected) {
    this.#counts(state);
    this.#faults(state);
    this.#rules(state);
    this.#robots(state, selected);
  }

  #counts(state) {
    const c = state.run?.counts;
    if (!c) return;
    const rows = [
      ['encounters', c.encounters], ['contacts', c.contacts], ['links', c.links], ['unlinks', c.unlinks],
      ['updates', c.updates], ['label resets', c.resets], ['bonds formed / broken', `${c.bonds_formed} / ${c.bonds_broken}`],
      ['wrong structures', c.wrong_structures], ['stale-label firings', c.stale_firings], ['bonds lost', c.bonds_lost],
      ['latches timed out', c.timeout_releases], ['robots lost', c.lost],
    ];
    const key = JSON.stringify(rows);
    if (key === this.countsKey) return;
    this.countsKey = key;
    this.counts.textContent = '';
    for (const [k, v] of rows) {
      const tr = document.createElement('tr');
      cell(tr, k); cell(tr, String(v));
      this.counts.appendChild(tr);
    }
  }

  #faults(state) {
    const total = state.run?.counts?.faults ?? state.faults.length;
    this.faultCount.textContent = total ? `(${total})` : '';
    const first = state.faults.length ? state.faults[0].i : 0;
    for (const f of state.faults) {
      if (f.i < this.shownFaults) continue;
      const li = document.createElement('li');
      li.dataset.kind = f.kind;
      li.value = f.i + 1;
      li.textContent = `t ${seconds(f.t)}: ${f.detail}`;
      this.faults.prepend(li);
      this.shownFaults = f.i + 1;
    }
    while (this.faults.children.length > 200) this.faults.lastChild.remove();
    if (first > this.shownFaults) this.shownFaults = first;
  }

  #rules(state) {
    const rules = state.hello?.rules ?? [], firings = state.tables?.firings ?? [];
    const key = JSON.stringify(firings) + rules.length;
    if (key === this.ruleKey) return;
    this.ruleKey = key;
    this.rules.textContent = '';
    rules.forEach((r, i) => {
      const tr = document.createElement('tr');
      cell(tr, String(i)); cell(tr, r.kind); cell(tr, r.text); cell(tr, String(firings[i] ?? 0));
      this.rules.appendChild(tr);
    });
  }

  #robots(state, selected) {
    const r = state.robots, n = state.hello?.connectors ?? 4;
    const q = this.filter.value.trim();
    const ids = [];
    if (selected >= 0 && selected < r.count) ids.push(selected);
    for (let i = 0; i < r.count && ids.length < ROBOT_ROWS; i++) {
      if (i === selected) continue;
      if (q && String(i) !== q && String(r.labelA[i]) !== q) continue;
      ids.push(i);
    }
    const rows = ids.map((i) => [i, labelText(r.labelA[i], r.labelN[i]), slotsText(r.latched[i], n),
      slotsText(r.bonded[i], n), r.flags[i] & BUSY ? 'busy' : '', r.committed[i], r.aborted[i], r.assembly[i],
      r.flags[i] & LOST ? 'lost' : r.flags[i] & ENDED ? 'ended' : r.flags[i] & SEEN ? 'alive' : 'not seen']);
    const key = JSON.stringify(rows) + selected;
    if (key === this.robotKey) return;
    this.robotKey = key;
    this.robots.textContent = '';
    for (const row of rows) {
      const tr = document.createElement('tr');
      tr.dataset.robot = row[0];
      if (row[0] === selected) tr.className = 'selected';
      for (const v of row) cell(tr, String(v));
      this.robots.appendChild(tr);
    }
    this.page.textContent = r.count > ROBOT_ROWS ? `first ${ids.length} of ${r.count}` : '';
  }
}
