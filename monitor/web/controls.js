// The run controls: pause, resume, a new real-time factor, stop. The world
// owns the clock; these only ask it (through the monitor), and the buttons
// follow the state it reports.

export class Controls {
  constructor(send) {
    this.send = send;
    this.pause = document.getElementById('pause');
    this.resume = document.getElementById('resume');
    this.rtfInput = document.getElementById('rtf-input');
    this.rtfSet = document.getElementById('rtf-set');
    this.stop = document.getElementById('stop');
    this.note = document.getElementById('control-note');
    this.pause.addEventListener('click', () => this.send({ op: 'pause' }));
    this.resume.addEventListener('click', () => this.send({ op: 'resume' }));
    this.rtfSet.addEventListener('click', () => this.#setRate());
    this.rtfInput.addEventListener('keydown', (e) => { if (e.key === 'Enter') this.#setRate(); });
    this.stop.addEventListener('click', () => {
      if (window.confirm('Stop the run? Every robot process ends.')) this.send({ op: 'stop' });
    });
  }

  #setRate() {
    const v = Number(this.rtfInput.value);
    if (!(v > 0) || !Number.isFinite(v)) { this.note.textContent = 'the factor must be a positive number'; return; }
    this.note.textContent = '';
    this.send({ op: 'rate', value: v });
  }

  update(state, connected) {
    const s = state.run?.state;
    // A replay has a timeline instead (ReplayBar); the run's controls go.
    document.getElementById('controls').querySelectorAll('button, input').forEach((e) => {
      if (e.closest('label')?.id !== 'flow-toggle-label' && e.id !== 'colour-by') e.hidden = !!state.run?.replay;
    });
    document.querySelector('label:has(#rtf-input)').hidden = !!state.run?.replay;
    // A monitor without the run's control key watches only.
    const allowed = state.hello?.controls !== false;
    if (state.hello && !allowed) this.note.textContent = 'watching only: this monitor has no control key for the run';
    const live = allowed && connected && state.hello && (s === 'running' || s === 'paused');
    this.pause.disabled = !(live && s === 'running');
    this.resume.disabled = !(live && s === 'paused');
    this.rtfSet.disabled = !live;
    this.stop.disabled = !(live || (allowed && connected && s === 'waiting'));
    if (document.activeElement !== this.rtfInput && state.run?.rtf) this.rtfInput.placeholder = String(state.run.rtf);
  }
}

// A replay's timeline: play or pause, speed, a slider to seek, a step to the
// next rule event, a jump to the next fault. Positions are simulated seconds.
export class ReplayBar {
  constructor(send) {
    this.send = send;
    this.bar = document.getElementById('replay');
    this.play = document.getElementById('replay-play');
    this.slider = document.getElementById('replay-slider');
    this.time = document.getElementById('replay-time');
    this.speed = document.getElementById('replay-speed');
    this.dragging = false;
    this.play.addEventListener('click', () => this.send({ op: this.playing ? 'pause' : 'play' }));
    document.getElementById('replay-step').addEventListener('click', () => this.send({ op: 'step' }));
    document.getElementById('replay-fault').addEventListener('click', () => this.send({ op: 'next_fault' }));
    this.slider.addEventListener('input', () => { this.dragging = true; this.time.textContent = this.#label(this.#at()); });
    this.slider.addEventListener('change', () => { this.dragging = false; this.send({ op: 'seek', t: this.#at() }); });
    this.speed.addEventListener('keydown', (e) => {
      const v = Number(this.speed.value);
      if (e.key === 'Enter' && v > 0) this.send({ op: 'speed', value: v });
    });
  }

  #at() {
    const r = this.replay;
    return r ? r.start + (r.end - r.start) * Number(this.slider.value) / 1000 : 0;
  }
  #label(t) { return `${t.toFixed(1)} s of ${this.replay?.end.toFixed(1) ?? '–'} s`; }

  update(state) {
    const r = state.run?.replay;
    this.bar.hidden = !r;
    if (!r) return;
    this.replay = r;
    this.playing = r.playing;
    this.play.textContent = r.playing ? 'Pause' : 'Play';
    if (!this.dragging) {
      this.slider.value = String(Math.round((r.t - r.start) / Math.max(1e-9, r.end - r.start) * 1000));
      this.time.textContent = this.#label(r.t) + (r.note ? ` · ${r.note}` : '');
    }
    if (document.activeElement !== this.speed) this.speed.placeholder = String(+r.speed.toPrecision(4));
  }
}
