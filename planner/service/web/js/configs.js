// The configuration table of the selected waypoint: one row per IK branch that exists, in the
// fixed branch order of the paper's Table 6 (labels U/D, L/R, N/F), with the within-limits
// flag (and which joints are outside), the in-limit 2*pi variants and the singularity flags.
// Clicking a row shows that posture as the ghost arm.

const SHORT = { up: 'U', down: 'D', left: 'L', right: 'R', noflip: 'N', flip: 'F' };
const f3 = (v) => (Math.abs(v) < 5e-6 ? 0 : v).toFixed(4);

export class ConfigTable {
  constructor(tbody, statusEl, { onPick }) {
    this.tbody = tbody;
    this.statusEl = statusEl;
    this.onPick = onPick;
    this.rows = [];
    this.picked = null;
  }

  clear(message = '') {
    this.rows = [];
    this.picked = null;
    this.tbody.replaceChildren();
    this.statusEl.textContent = message;
  }

  show(answer) {
    this.rows = answer.branches || [];
    this.picked = null;
    this.statusEl.textContent = answer.reason;
    this.tbody.replaceChildren(...this.rows.map((b, i) => this.row(b, i)));
  }

  row(b, i) {
    const tr = document.createElement('tr');
    tr.dataset.branch = String(b.branch);
    if (!b.within_limits) tr.classList.add('out');
    const s = b.singular;
    // wrist/shoulder: the solver's own singular cases; near wrist: |θ5| within the planner's warning distance
    const sing = [s.wrist ? 'wrist' : (s.near_wrist ? '≈ wrist' : ''), s.shoulder ? 'shoulder' : ''].filter(Boolean).join(' ');
    const cells = [String(b.branch + 1), SHORT[b.labels.elbow], SHORT[b.labels.shoulder], SHORT[b.labels.wrist],
      ...b.joints_deg.map(f3),
      b.within_limits ? 'yes' : `no (J${b.outside_limits.map((j) => j + 1).join(', J')})`,
      String(b.variants), s.sin_theta5.toFixed(4), sing || '–'];
    cells.forEach((c, k) => {
      const td = document.createElement('td');
      td.textContent = c;
      if (k >= 4 && k < 10 && b.outside_limits.includes(k - 4)) td.classList.add('bad');
      if (k === 10 && !b.within_limits) td.classList.add('bad');
      tr.append(td);
    });
    tr.addEventListener('click', () => this.pick(i));
    return tr;
  }

  pick(i) {
    this.picked = i;
    [...this.tbody.rows].forEach((r, k) => r.classList.toggle('picked', k === i));
    this.onPick(i === null ? null : this.rows[i]);
  }
}
