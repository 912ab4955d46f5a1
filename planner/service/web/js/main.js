// The page: wires the job fields, the waypoint table, the 3D view, the configuration table and
// the plan panel together; routes every API error to the field it concerns. window.sixr is a
// read-only view of the page's state for tests and for the curious.
import { api, problems, target } from './api.js';
import { ConfigTable } from './configs.js';
import { orientationKind, WaypointTable } from './editor.js';
import { inv, mul, poseMatrix } from './frames.js';
import { PlanPanel } from './plan.js';
import { View } from './scene.js';

const $ = (id) => document.getElementById(id);
const nums = (text) => { const v = text.trim().split(/[\s,]+/).filter(Boolean).map(Number); return v.some((x) => !Number.isFinite(x)) ? null : v; };

const state = { robot: null, urdfText: null, extras: {}, toolTransform: null, toolExtras: {}, cell: null, cellSeq: 0, busy: 0, ikSeq: 0, lastIk: null, ready: false,
  reachSeq: 0, reachPending: false, reach: [] };
const view = new View($('view'));
const table = new WaypointTable(document.querySelector('#wps tbody'), { onChange: waypointsChanged, onSelect: selectionChanged });
const jointNames = () => state.robot && state.robot.joint_names;   // the robot file's (KUKA: A1..A6)
const configs = new ConfigTable(document.querySelector('#cfgs tbody'), $('cfg-status'),
  { onPick: (b) => view.setGhost(b ? b.joints_deg : null), chosenEl: $('cfg-chosen'), jointNames });
const planPanel = new PlanPanel({ view, jointNames });

// ------------------------------------------------------------------ field errors
function fieldError(name, msg) {
  const slot = document.querySelector(`[data-err="${name}"]`);
  if (!slot) return false;
  slot.textContent = slot.textContent ? `${slot.textContent}\n${msg}` : msg;
  return true;
}

function clearErrors(names) {
  document.querySelectorAll('[data-err]').forEach((e) => { if (!names || names.includes(e.dataset.err)) e.textContent = ''; });
}

const TOP_FIELD = { robot: 'robot', tool: 'tool', tool_mm: 'tool', profile: 'profile', weights: 'profile', dialect: 'dialect', mode: 'mode',
  work_frame: 'work_frame', start_deg: 'start_deg', return_home: 'return_home', name: 'name', waypoints: 'waypoints' };

// Place every problem of an API error beside its field; what has no field goes to `fallback`.
function routeError(err, fallback = 'plan', wpIndex = null) {
  for (const { loc, msg } of problems(err.detail)) {
    const t = target(loc);
    if (t.wp !== null && table.showError(t.wp, t.field, `${loc}: ${msg}`)) continue;
    if (wpIndex !== null && ['xyz_mm', 'noa', 'rpy_deg', 'quat_wxyz', 'orientation', 'q_ref_deg'].includes(t.top)) {
      table.showError(wpIndex, t.top === 'xyz_mm' ? 'xyz' : 'orient', `${loc}: ${msg}`);
      continue;
    }
    if (TOP_FIELD[t.top] && fieldError(TOP_FIELD[t.top], loc ? `${loc}: ${msg}` : msg)) continue;
    fieldError(fallback, loc ? `${loc}: ${msg}` : msg);
  }
}

// ------------------------------------------------------------------ the job
function workFrame() {
  const xyz = nums($('wf-xyz').value), rpy = nums($('wf-rpy').value);
  return { xyz_mm: xyz, rpy_deg: rpy };
}

// The job as a job file would hold it; {job, errors} (errors: [[field, message]] found here).
function readJob() {
  const errors = [];
  const job = { ...state.extras, name: $('jobname').value.trim() || 'job', robot: $('robot').value };
  const tool = $('tool').value.trim();
  if (state.toolTransform) job.tool = { ...state.toolTransform };
  else if (tool !== '') {
    if (!Number.isFinite(Number(tool))) errors.push(['tool', 'tool.length_mm: expected a number']);
    else job.tool = { length_mm: Number(tool) };
  }
  if (Object.keys(state.toolExtras).length) job.tool = { ...(job.tool || {}), ...state.toolExtras };   // collision shape, load
  const wf = workFrame();
  if (!wf.xyz_mm || wf.xyz_mm.length !== 3) errors.push(['work_frame', 'work_frame.xyz_mm: expected 3 numbers']);
  if (!wf.rpy_deg || wf.rpy_deg.length !== 3) errors.push(['work_frame', 'work_frame.rpy_deg: expected 3 numbers']);
  job.work_frame = wf;
  const start = $('start').value.trim();
  if (start) {
    const q = nums(start);
    if (!q || q.length !== 6) errors.push(['start_deg', 'start_deg: expected 6 numbers (deg), or empty for the robot home']);
    job.start_deg = q;
  }
  if ($('home').checked) job.return_home = { fj: Number($('home-fj').value), pl: Number($('home-pl').value) };
  job.waypoints = JSON.parse(JSON.stringify(table.waypoints));
  return { job, errors };
}

function T_base_work() {
  const wf = workFrame();
  return wf.xyz_mm && wf.xyz_mm.length === 3 && wf.rpy_deg && wf.rpy_deg.length === 3 ? poseMatrix(wf) : null;
}

async function loadJob(job) {
  const known = ['name', 'robot', 'tool', 'work_frame', 'start_deg', 'return_home', 'waypoints'];
  state.extras = Object.fromEntries(Object.entries(job).filter(([k]) => !known.includes(k)));
  $('jobname').value = job.name || 'job';
  const wf = job.work_frame || {};
  $('wf-xyz').value = (wf.xyz_mm || [0, 0, 0]).join(' ');
  $('wf-rpy').value = (wf.rpy_deg || [0, 0, 0]).join(' ');
  clearErrors();
  if (wf.quat_wxyz) fieldError('work_frame', 'work_frame.quat_wxyz: the page edits rpy_deg; give the work frame as rpy_deg');
  $('start').value = job.start_deg ? job.start_deg.join(' ') : '';
  $('home').checked = !!job.return_home;
  if (job.return_home) { $('home-fj').value = job.return_home.fj ?? 100; $('home-pl').value = job.return_home.pl ?? 10; }
  const tool = job.tool || {};
  const FORM = ['length_mm', 'xyz_mm', 'rpy_deg', 'quat_wxyz'];   // the page edits the length; the rest is kept as imported
  state.toolExtras = Object.fromEntries(Object.entries(tool).filter(([k]) => !FORM.includes(k)));
  state.toolTransform = tool.length_mm == null && (tool.xyz_mm || tool.rpy_deg || tool.quat_wxyz)
    ? Object.fromEntries(Object.entries(tool).filter(([k]) => FORM.includes(k))) : null;
  $('tool').disabled = !!state.toolTransform;
  if (job.profile) ensureProfile(job.profile);
  for (const p of Object.keys(job.weights || {})) ensureProfile(p);
  if (job.profile) $('profile').value = job.profile;
  $('robot').value = job.robot;
  if ($('robot').value !== job.robot) { fieldError('robot', `robot: ${JSON.stringify(job.robot)} is not in the library`); return; }
  $('tool').value = tool.length_mm ?? '';
  table.load(job.waypoints || []);
  await robotChanged({ keepTool: true });
  if (state.toolTransform) fieldError('tool', 'tool: a flange->TCP transform from the imported job (drawn and planned as given)');
}

function ensureProfile(name) {
  if (![...$('profile').options].some((o) => o.value === name)) $('profile').append(new Option(name, name));
}

// ------------------------------------------------------------------ robot and view
function busy(delta) { state.busy += delta; $('status').textContent = state.busy ? 'working…' : ''; }

async function robotChanged({ keepTool = false } = {}) {
  const name = $('robot').value;
  clearErrors(['robot', 'tool']);
  busy(1);
  try {
    state.robot = await api.robot(name);
    configs.setJointNames(state.robot.joint_names);
    if (!keepTool) $('tool').value = state.robot.default_tool_mm;
    await reloadUrdf();
  } catch (e) {
    routeError(e, 'robot');
  } finally { busy(-1); }
  planPanel.clear();
  configs.markChosen(null);
}

async function reloadUrdf() {
  const tool = $('tool').value.trim();
  state.urdfText = await api.urdf(state.robot.name, state.toolTransform || (tool === '' ? null : Number(tool)));
  const reach = state.robot.dh.reduce((s, r) => s + Math.abs(r.a_mm) + Math.abs(r.b_mm), 0) / 1000;
  view.setRobot(state.urdfText, state.robot.urdf_joint_map, reach);
  view.reach_m = reach + toolReach_m();
  const start = nums($('start').value);
  view.setArm(start && start.length === 6 ? start : state.robot.home_deg);
  updateTargets();
  refreshIk();
  refreshCell();
}

// ------------------------------------------------------------------ the cell (obstacles, tool shape)
// The job's cell fields as the API takes them (the job's keys), {} without any.
const CELL_KEYS = ['obstacles', 'clearance_mm', 'self_collision'];
function cellFields(job) {
  return Object.fromEntries(CELL_KEYS.filter((k) => job[k] != null).map((k) => [k, job[k]]));
}

// The robot's tool in a request: the job's tool table when it has more than a length (a
// transform, a collision radius or mesh), else tool_mm.
function toolFields(job) {
  if (state.toolTransform || Object.keys(state.toolExtras).length) return job.tool ? { tool: job.tool } : {};
  return job.tool && job.tool.length_mm != null ? { tool_mm: job.tool.length_mm } : {};
}

// Draw the job's obstacles and the tool's shape as the planner reads them (POST /v1/cell).
async function refreshCell() {
  const seq = ++state.cellSeq;
  if (!state.robot) return;
  const { job } = readJob();
  if (!T_base_work()) return;
  busy(1);
  try {
    const cell = await api.cell({ robot: job.robot, ...toolFields(job), work_frame: job.work_frame, ...cellFields(job) });
    if (seq !== state.cellSeq) return;
    state.cell = cell;
    view.setCell(cell);
  } catch (e) {
    if (seq !== state.cellSeq) return;
    state.cell = null;
    view.setCell(null);
    routeError(e, 'plan');
  } finally { busy(-1); }
}

// How far the TCP can lie from the flange (m): the tool length, or the length of the tool
// transform's offset (for the drag clamp's reach sphere).
function toolReach_m() {
  const t = state.toolTransform;
  if (t) return t.xyz_mm ? Math.hypot(...t.xyz_mm) / 1000 : 0;
  const v = Number($('tool').value);
  return Math.abs(Number.isFinite(v) && $('tool').value.trim() !== '' ? v : (state.robot ? state.robot.default_tool_mm : 0)) / 1000;
}

function updateTargets() {
  const Tw = T_base_work();
  const Ts = table.waypoints.map((wp) => {
    if (!Tw || !wp.xyz_mm || wp.xyz_mm.some((v) => !Number.isFinite(v))) return null;
    try {
      const p = orientationKind(wp) === 'approach' ? { xyz_mm: wp.xyz_mm } : wp;
      return mul(Tw, poseMatrix(p));
    } catch { return null; }
  });
  view.setTargets(Ts, table.selected);
  refreshReach();
}

function waypointsChanged(i, { fromGizmo = false } = {}) {
  table.clearErrors();
  clearErrors(['waypoints', 'plan']);
  if (!fromGizmo) updateTargets(); else refreshReach();
  if (i === null || i === table.selected) refreshIk();
  jobChanged();
}

// The job on screen is no longer the planned one: the program says STALE and the table no
// longer marks the plan's configuration.
function jobChanged() {
  planPanel.markStale();
  configs.markChosen(null);
}

// The plan's configuration at waypoint i ({waypoint, label, joints_deg}), or null without a
// current plan.
function planChoiceAt(i) {
  const r = planPanel.result;
  if (!r || planPanel.stale || !r.summary.labels || i >= r.summary.labels.length) return null;
  return { waypoint: i, label: r.summary.labels[i], joints_deg: r.summary.joints_deg[i] };
}

function selectionChanged() {
  updateTargets();
  refreshIk();
}

view.onGizmo = (i, matrixWorld) => {
  const Tw = T_base_work();
  if (!Tw) return;
  const e = matrixWorld.elements;
  const T = [0, 1, 2, 3].map((r) => [0, 1, 2, 3].map((c) => e[c * 4 + r]));
  const Tl = mul(inv(Tw), T);
  const rotate = view.gizmo.mode === 'rotate';
  table.setPose(i, [0, 1, 2].map((k) => Tl[k][3] * 1000), rotate ? [0, 1, 2].map((r) => Tl[r].slice(0, 3)) : null);
};

// ------------------------------------------------------------------ IK of the selected waypoint
// The /v1/ik request for a waypoint of the job on screen (not for an approach-only one).
function ikBody(wp, allBranches, job = readJob().job) {
  const kind = orientationKind(wp);
  // the configuration table (all branches) marks what each configuration hits; the reach check does not ask
  const body = { robot: job.robot, xyz_mm: wp.xyz_mm, all_branches: allBranches, work_frame: job.work_frame,
    ...toolFields(job), ...(allBranches ? cellFields(job) : {}) };
  body[kind] = kind === 'noa' ? [...wp.noa.n, ...wp.noa.o, ...wp.noa.a] : wp[kind];
  return body;
}

// ------------------------------------------------------------------ reach of every waypoint
// Every waypoint with a full orientation is solved (/v1/ik, answers cached by request) after
// each change; one without a configuration inside the joint limits (beyond reach, inside the
// minimum radius, or every branch outside the limits) gets a red target, a marked row and a
// line in #reach-msg naming it. Approach-only waypoints are not checked (the planner samples
// their rotation), nor are those whose fields the IK refuses (their errors show when planned).
const reachCache = new Map();
let reachTimer = null;
function refreshReach() {
  clearTimeout(reachTimer);
  state.reachPending = true;
  reachTimer = setTimeout(runReach, 150);
}

async function runReach() {
  reachTimer = null;
  const seq = ++state.reachSeq;
  busy(1);
  try {
    const { job } = readJob();
    const ok = state.robot && T_base_work();
    const answers = await Promise.all(table.waypoints.map(async (wp) => {
      if (!ok || orientationKind(wp) === 'approach') return null;
      const key = JSON.stringify(ikBody(wp, false, job));
      if (!reachCache.has(key)) {
        if (reachCache.size > 500) reachCache.clear();
        reachCache.set(key, api.ik(JSON.parse(key)).catch(() => { reachCache.delete(key); return null; }));   // a refusal is not cached
      }
      return reachCache.get(key);
    }));
    if (seq !== state.reachSeq) return;
    state.reach = answers.map((a, i) => (a && a.status !== 'ok' ? { index: i, status: a.status, reason: a.reason } : null)).filter(Boolean);
    showReach();
  } finally {
    busy(-1);
    // pending until the last request is answered and no newer one waits on its timer
    if (seq === state.reachSeq && reachTimer === null) state.reachPending = false;
  }
}

function showReach() {
  const bad = state.reach;
  view.setUnreachable(bad.map((r) => r.index));
  table.markUnreachable(Object.fromEntries(bad.map((r) => [r.index, r.reason])));
  $('reach-msg').textContent = bad.map(({ index, reason }) => {
    const name = table.waypoints[index] && table.waypoints[index].name;
    return `waypoint ${index + 1}${name ? ` (${name})` : ''} cannot be reached: ${reason}`;
  }).join('\n');
}

let ikTimer = null;
function refreshIk() {
  clearTimeout(ikTimer);
  state.ikPending = true;
  ikTimer = setTimeout(runIk, 120);
}

// ikPending (counted in state().busy) stays set while a newer refresh waits on its timer: an
// answer to an older request is not the page at rest
async function runIk() {
  ikTimer = null;
  try { await ikOnce(); } finally { if (ikTimer === null) state.ikPending = false; }
}

async function ikOnce() {
  const i = table.selected;
  const wp = table.waypoints[i];
  const seq = ++state.ikSeq;
  view.setGhost(null);
  if (!wp || !state.robot) { configs.clear(); return; }
  $('cfg-title').textContent = `waypoint ${i + 1}${wp.name ? ` (${wp.name})` : ''}`;
  if (orientationKind(wp) === 'approach') { configs.clear('approach-only target: the planner samples the rotation about the tool axis'); return; }
  const body = ikBody(wp, true);
  busy(1);
  try {
    const ans = await api.ik(body);
    if (seq !== state.ikSeq) return;
    state.lastIk = { index: i, answer: ans };
    configs.show(ans);
    configs.markChosen(planChoiceAt(i));
  } catch (e) {
    if (seq !== state.ikSeq) return;
    state.lastIk = { index: i, error: e.detail };
    configs.clear('no configurations: see the marked field');
    routeError(e, 'waypoints', i);
  } finally { busy(-1); }
}

// ------------------------------------------------------------------ plan
async function plan() {
  clearErrors();
  table.clearErrors();
  const { job, errors } = readJob();
  const cells = table.localErrors();
  planPanel.clear();   // a program on screen is always the one of the job on screen
  configs.markChosen(null);
  if (errors.length || cells.length) {
    errors.forEach(([f, m]) => fieldError(f, m));
    if (cells.length) fieldError('waypoints', `${cells.length} waypoint field(s) do not parse: fix the marked cells first`);
    return;
  }
  busy(1);
  $('plan').disabled = true;
  try {
    await planPanel.plan(job, { dialect: $('dialect').value, profile: $('profile').value || null, mode: $('mode').value });
    $('status').dataset.planned = '1';
    if (state.lastIk && state.lastIk.answer && state.lastIk.index === table.selected) configs.markChosen(planChoiceAt(table.selected));
  } catch (e) {
    if (e.detail !== undefined) routeError(e, 'plan'); else fieldError('plan', String(e));
    $('status').dataset.planned = '0';
  } finally { busy(-1); $('plan').disabled = false; }
}

// ------------------------------------------------------------------ import / export
async function importJob() {
  clearErrors(['import']);
  let text = $('import-text').value;
  const file = $('import-file').files[0];
  if (!text.trim() && file) text = await file.text();
  const format = text.trim().startsWith('{') ? 'json' : 'toml';
  try {
    const { job } = await api.importJob(text, format);
    await loadJob(job);
    $('import-box').hidden = true;
  } catch (e) { routeError(e, 'import'); }
}

function exportJob() {
  const { job } = readJob();
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([JSON.stringify(job, null, 2)], { type: 'application/json' }));
  a.download = `${job.name}.json`;
  a.click();
  URL.revokeObjectURL(a.href);
}

// ------------------------------------------------------------------ boot
async function boot() {
  const [robots, profiles, dialects] = await Promise.all([api.robots(), api.profiles(), api.dialects()]);
  robots.forEach((r) => $('robot').append(new Option(`${r.name} — ${r.title}`, r.name)));
  $('profile').append(new Option("job's (or paper)", ''));
  profiles.forEach((p) => { const o = new Option(p.name, p.name); o.title = p.description; $('profile').append(o); });
  dialects.forEach((d) => $('dialect').append(new Option(d, d)));
  $('robot').value = 'lai6r';
  $('robot').addEventListener('change', () => robotChanged());
  $('tool').addEventListener('change', async () => { clearErrors(['tool']); busy(1); try { await reloadUrdf(); } catch (e) { routeError(e, 'tool'); } finally { busy(-1); } });
  for (const id of ['wf-xyz', 'wf-rpy']) $(id).addEventListener('change', () => { clearErrors(['work_frame']); if (!T_base_work()) fieldError('work_frame', 'work_frame: expected 3 numbers in each field'); updateTargets(); refreshIk(); refreshCell(); });
  $('start').addEventListener('change', () => { const q = nums($('start').value); if (q && q.length === 6) view.setArm(q); });
  // any other change of the job (tool, frame, start, return home) or of the plan's options makes the plan on screen stale
  for (const box of [document.querySelector('header'), $('jobbox')]) {
    box.addEventListener('change', (e) => { if (!e.target.closest('#import-box')) jobChanged(); });
  }
  $('plan').addEventListener('click', plan);
  $('wp-add').addEventListener('click', () => table.add());
  $('import-open').addEventListener('click', () => { $('import-box').hidden = !$('import-box').hidden; });
  $('import-go').addEventListener('click', importJob);
  $('export').addEventListener('click', exportJob);
  $('ghost-off').addEventListener('click', () => configs.pick(null));
  for (const mode of ['move', 'rotate']) {
    $(`gz-${mode}`).addEventListener('click', () => {
      view.setGizmoMode(mode === 'move' ? 'translate' : 'rotate');
      $('gz-move').classList.toggle('on', mode === 'move');
      $('gz-rotate').classList.toggle('on', mode === 'rotate');
    });
  }
  // a first job: one waypoint at the home pose of the default robot
  const robot = await api.robot('lai6r');
  const home = await api.fk({ robot: 'lai6r', tool_mm: robot.default_tool_mm, joints_deg: robot.home_deg });
  const r6 = (v) => +v.toFixed(6);
  await loadJob({ name: 'job', robot: 'lai6r', tool: { length_mm: robot.default_tool_mm },
    waypoints: [{ xyz_mm: home.xyz_mm.map(r6), noa: { n: home.noa.n.map(r6), o: home.noa.o.map(r6), a: home.noa.a.map(r6) }, motion: 'movj', fj: 50, pl: 10 }] });
  state.ready = true;
  document.body.dataset.ready = '1';
}

// ------------------------------------------------------------------ read-only test hook
const copy = (x) => (x == null ? x : JSON.parse(JSON.stringify(x)));
window.sixr = Object.freeze({
  state: () => ({
    ready: state.ready, busy: state.busy + (state.ikPending ? 1 : 0) + (state.reachPending ? 1 : 0), robot: state.robot && state.robot.name,
    job: readJob().job, joint_names: copy(jointNames()), reach_m: view.reach_m, unreachable: copy(state.reach),
    selected: table.selected, ik: copy(state.lastIk), configRows: copy(configs.rows), picked: configs.picked, chosen: configs.chosen,
    ghost: { visible: !!(view.ghost && view.ghost.visible), joints_deg: copy(view.ghostDeg), tcp_m: view.ghost && view.ghost.visible ? view.tcpOf(view.ghost) : null },
    arm: { joints_deg: copy(view.armDeg), tcp_m: view.tcpOf(view.arm) },
    time: planPanel.time, duration: planPanel.traj ? planPanel.traj.duration : null, planned: !!planPanel.result,
    tcp_speed_mm_s: planPanel.tcpSpeed(),
    cell: copy(state.cell), cellDrawn: view.cellInfo(), clearance: copy(planPanel.clearance),
  }),
  fkProbe: (qDeg) => view.fkProbe(qDeg),   // T_base_tcp of the drawn URDF model (m), a separate instance
  gizmoHandle: () => view.gizmoHandle(),   // screen points to drag the gizmo's x arrow with a mouse
  targetScreen: (i) => view.targetScreen(i),   // where waypoint i's target is drawn, and the canvas box
});

boot().catch((e) => { fieldError('plan', `the page could not start: ${e.message}`); });
