// The configuration table of the selected waypoint: one row per IK branch the API returns
// (``branches`` of POST /v1/ik with all_branches; as many as it lists: 8 for today's solver
// classes, more for a class with more branches), in the API's order, with the branch's label as
// the API gives it (``labels.short``, e.g. ULN: the paper's Table 6 letters U/D, L/R, N/F; its
// words in the cell's title), the within-limits flag (and which joints are outside), the
// in-limit 2*pi variants and the singularity flags.
// Clicking a row shows that posture as the ghost arm. After a plan, the row of the branch the
// selection chose at this waypoint is marked (class `chosen`, a drawn check mark labelled
// "chosen by the plan") and the note under the table gives the planned joints (a 2*pi variant
// of the row's where the plan took one). Joint names are the robot file's (KUKA A1..A6).
// With a cell (the job's obstacles or self_collision: the answer has clearance_mm), a last
// column names what each configuration hits ("link2–ball 4.0 mm", class `collides` on the row)
// or says "free"; without one the column is hidden.

const f3 = (v) => (Math.abs(v) < 5e-6 ? 0 : v).toFixed(4);
const SVG = 'http://www.w3.org/2000/svg';
const DEFAULT_NAMES = ['J1', 'J2', 'J3', 'J4', 'J5', 'J6'];
const FIRST_JOINT = 2;   // the cell of J1: after the row number and the label

function chosenMark() {   // a check mark drawn as a path: no font glyph, an accessible name
  const svg = document.createElementNS(SVG, 'svg');
  svg.setAttribute('viewBox', '0 0 12 12');
  svg.setAttribute('class', 'chosen-mark');
  svg.setAttribute('role', 'img');
  svg.setAttribute('aria-label', 'chosen by the plan');
  const title = document.createElementNS(SVG, 'title');
  title.textContent = 'chosen by the plan';
  const path = document.createElementNS(SVG, 'path');
  path.setAttribute('d', 'M1.5 6.5 L4.7 9.5 L10.5 2.5');
  svg.append(title, path);
  return svg;
}

export class ConfigTable {
  constructor(tbody, statusEl, { onPick, chosenEl, jointNames }) {
    this.tbody = tbody;
    this.statusEl = statusEl;
    this.chosenEl = chosenEl;
    this.onPick = onPick;
    this.jointNames = () => (jointNames && jointNames()) || DEFAULT_NAMES;
    this.rows = [];
    this.picked = null;
    this.chosen = null;   // index into rows of the plan's choice, or null
  }

  // The joint columns' headings: the robot file's joint names.
  setJointNames(names) {
    this.tbody.closest('table').querySelectorAll('th[data-joint]').forEach((th) => {
      th.textContent = (names || DEFAULT_NAMES)[Number(th.dataset.joint)];
    });
  }

  // Mark the plan's configuration: plan = {waypoint, label ('ULN'...), joints_deg} or null (no
  // plan, or the job changed since). The row is the branch with the plan's label (the selection
  // labels each waypoint by the branch it took); the note says when the planned joints are more
  // than a 2*pi variant of the row's (at a singular wrist the plan keeps theta4 from its neighbour).
  markChosen(plan) {
    this.chosen = null;
    this.chosenEl.textContent = '';
    [...this.tbody.rows].forEach((r) => { r.classList.remove('chosen'); r.removeAttribute('aria-current'); r.querySelectorAll('.chosen-mark').forEach((m) => m.remove()); });
    if (!plan) return;
    const k = this.rows.findIndex((b) => b.labels.short === plan.label);
    const names = this.jointNames();
    const joints = plan.joints_deg.map((v, j) => `${names[j]} ${f3(v)}`).join(', ');
    if (k < 0) {
      this.chosenEl.textContent = `the plan chose ${plan.label} at waypoint ${plan.waypoint + 1} (${joints} deg), which is not a row of this table`;
      return;
    }
    this.chosen = k;
    const tr = this.tbody.rows[k];
    tr.classList.add('chosen');
    tr.setAttribute('aria-current', 'true');
    tr.cells[0].append(chosenMark());
    const same = this.rows[k].joints_deg.every((v, j) => Math.abs(((v - plan.joints_deg[j]) % 360 + 540) % 360 - 180) < 1e-3);
    this.chosenEl.textContent = `row ${k + 1} (${plan.label}) is the plan's configuration at waypoint ${plan.waypoint + 1}: ${joints} deg`
      + (same ? '' : ' (not a 2*pi variant of the row\'s joints)');
  }

  clear(message = '') {
    this.rows = [];
    this.picked = null;
    this.chosen = null;
    this.chosenEl.textContent = '';
    this.tbody.replaceChildren();
    this.statusEl.textContent = message;
  }

  show(answer) {
    this.rows = answer.branches || [];
    this.picked = null;
    this.chosen = null;
    this.chosenEl.textContent = '';
    this.statusEl.textContent = answer.reason;
    this.hasCell = answer.clearance_mm != null;
    const th = this.tbody.closest('table') && this.tbody.closest('table').querySelector('#cfg-coll');
    if (th) th.hidden = !this.hasCell;
    this.tbody.replaceChildren(...this.rows.map((b, i) => this.row(b, i)));
  }

  row(b, i) {
    const tr = document.createElement('tr');
    tr.dataset.branch = String(b.branch);
    if (!b.within_limits) tr.classList.add('out');
    const s = b.singular;
    // wrist/shoulder: the solver's own singular cases; near wrist: |θ5| within the planner's warning distance
    const sing = [s.wrist ? 'wrist' : (s.near_wrist ? '≈ wrist' : ''), s.shoulder ? 'shoulder' : ''].filter(Boolean).join(' ');
    const n = b.joints_deg.length;
    const cells = [String(b.branch + 1), b.labels.short,
      ...b.joints_deg.map(f3),
      b.within_limits ? 'yes' : `no (${b.outside_limits.map((j) => this.jointNames()[j]).join(', ')})`,
      String(b.variants), s.sin_theta5.toFixed(4), sing || '–'];
    cells.forEach((c, k) => {
      const td = document.createElement('td');
      td.textContent = c;
      if (k === 1) td.title = Object.entries(b.labels).filter(([part]) => part !== 'short').map(([part, word]) => `${part} ${word}`).join(', ');
      const j = k - FIRST_JOINT;
      if (j >= 0 && j < n && b.outside_limits.includes(j)) td.classList.add('bad');
      if (k === FIRST_JOINT + n && !b.within_limits) td.classList.add('bad');
      tr.append(td);
    });
    if (this.hasCell) {
      const td = document.createElement('td');
      const c = b.collision;
      td.textContent = c ? `${c.hits.join('–')} ${c.distance_mm.toFixed(1)} mm` : 'free';
      if (c) {
        td.classList.add('hit');
        td.title = c.distance_mm > 0 ? `${c.hits[0]} and ${c.hits[1]} are ${c.distance_mm.toFixed(1)} mm apart, closer than the clearance`
          : `${c.hits[0]} and ${c.hits[1]} overlap`;
        tr.classList.add('collides');
      }
      tr.append(td);
    }
    tr.addEventListener('click', () => this.pick(i));
    return tr;
  }

  pick(i) {
    this.picked = i;
    [...this.tbody.rows].forEach((r, k) => r.classList.toggle('picked', k === i));
    this.onPick(i === null ? null : this.rows[i]);
  }
}
