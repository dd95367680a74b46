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
    const live = connected && state.hello && (s === 'running' || s === 'paused');
    this.pause.disabled = !(live && s === 'running');
    this.resume.disabled = !(live && s === 'paused');
    this.rtfSet.disabled = !live;
    this.stop.disabled = !(live || (connected && s === 'waiting'));
    if (document.activeElement !== this.rtfInput && state.run?.rtf) this.rtfInput.placeholder = String(state.run.rtf);
  }
}
