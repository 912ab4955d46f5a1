// Planning: POST /v1/plan with the edited job, the NC program panel and downloads, and the
// playback of the planned trajectory (time slider, play, joint plot) from its CSV artifact.
import { api } from './api.js';
import { drawJointPlot, drawSpeedPlot, parseTrajectoryCsv, sample, speedAt } from './trajectory.js';

const $ = (id) => document.getElementById(id);

// The play button shows a drawn triangle or two bars (inline SVG in index.html, not a font
// glyph: U+23F8 is missing from common fonts and showed as a box); its label says what it does.
function setPlayButton(playing) {
  const b = $('play');
  b.classList.toggle('playing', playing);
  b.setAttribute('aria-label', playing ? 'pause' : 'play');
  b.title = playing ? 'pause' : 'play';
}

export class PlanPanel {
  constructor({ view, jointNames }) {
    this.view = view;
    this.jointNames = jointNames;
    this.result = null;
    this.traj = null;
    this.clearance = null;
    this.time = 0;
    this.playing = false;
    $('time').addEventListener('input', () => this.seek(Number($('time').value)));
    $('play').addEventListener('click', () => (this.playing ? this.stop() : this.play()));
    new ResizeObserver(() => this.drawPlot()).observe($('plot'));
    new ResizeObserver(() => this.drawPlot()).observe($('speed-plot'));
  }

  clear() {
    this.stop();
    this.result = this.traj = this.clearance = null;
    $('clearance').textContent = '';
    this.stale = false;
    $('nc').textContent = '';
    $('nc-info').textContent = '';
    $('warnings').textContent = '';
    for (const k of ['program', 'data', 'mcap', 'csv', 'plot']) { const a = $(`dl-${k}`); a.classList.add('disabled'); a.removeAttribute('href'); }
    $('dl-data').hidden = true;
    $('time').disabled = $('play').disabled = true;
    $('time-label').textContent = 't = –';
    this.view.setPath(null);
    this.drawPlot();
  }

  // Plan the job; returns the answer (throws ApiError with the service's message).
  async plan(job, { dialect, profile, mode }) {
    this.clear();
    const res = await api.plan({ job, dialect, profile, mode });
    this.result = res;
    const s = res.summary;
    $('nc').textContent = res.program;
    $('nc-info').textContent = `${s.dialect}, ${s.waypoints} waypoints, cycle ${s.cycle_time_s.toFixed(3)} s (${s.mode}, profile ${s.profile}); labels ${s.labels.join(' ')}`;
    $('warnings').textContent = s.warnings.length ? `warnings:\n${s.warnings.join('\n')}` : '';
    // the program's files keep the controller's names (KRL: NAME.src and its NAME.dat, named as the DEF)
    const files = s.program_files || [s.program_file];
    const names = { program: files[0], data: files[1], mcap: 'trajectory.mcap', csv: 'trajectory.csv', plot: 'joints.png' };
    for (const k of Object.keys(names)) {
      const a = $(`dl-${k}`);
      if (!res.artifacts[k]) continue;       // 'data' only for a program with a data file
      a.href = res.artifacts[k];
      a.setAttribute('download', k === 'program' || k === 'data' ? names[k] : `${s.job}_${names[k]}`);
      if (k === 'data') { a.hidden = false; a.textContent = `data (${names[k]})`; }
      a.classList.remove('disabled');
    }
    this.showClearance(await api.text(res.artifacts.plan));
    this.traj = parseTrajectoryCsv(await api.text(res.artifacts.csv));
    this.view.setPath(this.traj.xyz);
    const slider = $('time');
    slider.max = String(this.traj.duration);
    slider.step = String(this.traj.duration / 1000);
    slider.disabled = $('play').disabled = false;
    this.seek(0);
    return res;
  }

  // The plan's least clearance (plan.json's "cell": the pair and the move where it occurs), for
  // a job with a cell; nothing without one.
  showClearance(planJson) {
    const c = planJson && planJson.cell;
    if (!c || c.min_clearance_mm == null) { this.clearance = null; $('clearance').textContent = ''; return; }
    this.clearance = { mm: c.min_clearance_mm, pair: c.min_clearance_pair, move: c.min_clearance_move, clearance_mm: c.clearance_mm };
    $('clearance').textContent = `min clearance ${c.min_clearance_mm.toFixed(1)} mm (${c.min_clearance_pair.join('–')}, move ${c.min_clearance_move + 1});`
      + ` kept ≥ ${c.clearance_mm} mm`;
  }

  // The job was edited after this plan: say so beside the program (plan again to refresh it).
  markStale() {
    if (this.result) this.stale = true;
    if (this.result && !$('nc-info').textContent.startsWith('STALE')) {
      $('nc-info').textContent = `STALE (the job changed since this plan; plan again) — ${$('nc-info').textContent}`;
    }
  }

  seek(t) {
    if (!this.traj) return;
    this.time = Math.max(0, Math.min(t, this.traj.duration));
    $('time').value = String(this.time);
    const q = sample(this.traj, this.time);
    this.view.setArm(q);
    $('time-label').textContent = `t = ${this.time.toFixed(3)} s / ${this.traj.duration.toFixed(3)} s`;
    this.drawPlot();
  }

  play() {
    if (!this.traj) return;
    this.playing = true;
    setPlayButton(true);
    if (this.time >= this.traj.duration) this.time = 0;
    let last = performance.now();
    const step = (now) => {
      if (!this.playing) return;
      this.seek(this.time + (now - last) / 1000);
      last = now;
      if (this.time >= this.traj.duration) { this.stop(); return; }
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  }

  stop() {
    this.playing = false;
    setPlayButton(false);
  }

  drawPlot() {
    drawJointPlot($('plot'), this.traj, this.time, this.jointNames());
    drawSpeedPlot($('speed-plot'), this.traj, this.time);
  }

  tcpSpeed() { return this.traj ? speedAt(this.traj, this.time) : null; }   // mm/s at the cursor
}
