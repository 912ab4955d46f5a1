// The HTTP API of sixr serve (/v1): one fetch helper and the calls the page makes.
// Errors become ApiError(status, detail); detail is the service's text (or FastAPI's list).

export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === 'string' ? detail : JSON.stringify(detail));
    this.status = status;
    this.detail = detail;
  }
}

async function call(method, path, body) {
  const opts = { method, headers: {} };
  if (body !== undefined) {
    opts.headers['content-type'] = 'application/json';
    opts.body = JSON.stringify(body);
  }
  const r = await fetch(path, opts);
  const type = r.headers.get('content-type') || '';
  const data = type.includes('json') ? await r.json() : await r.text();
  if (!r.ok) throw new ApiError(r.status, data && data.detail !== undefined ? data.detail : data);
  return data;
}

function toolQuery(tool) {
  if (tool == null) return '';
  if (typeof tool === 'number') return `?tool_mm=${tool}`;
  const q = Object.entries(tool).filter(([k, v]) => v != null && ['xyz_mm', 'rpy_deg', 'quat_wxyz'].includes(k)).map(([k, v]) => `tool_${k}=${encodeURIComponent(v.join(','))}`);
  return q.length ? `?${q.join('&')}` : '';
}

export const api = {
  robots: () => call('GET', '/v1/robots'),
  robot: (name) => call('GET', `/v1/robots/${encodeURIComponent(name)}`),
  // tool: null (the robot's default), a length in mm, or a job's tool transform {xyz_mm, rpy_deg | quat_wxyz}
  urdf: (name, tool) => call('GET', `/v1/robots/${encodeURIComponent(name)}/urdf` + toolQuery(tool)),
  profiles: () => call('GET', '/v1/profiles'),
  dialects: () => call('GET', '/v1/dialects'),
  fk: (body) => call('POST', '/v1/fk', body),
  ik: (body) => call('POST', '/v1/ik', body),
  cell: (body) => call('POST', '/v1/cell', body),
  plan: (body) => call('POST', '/v1/plan', body),
  importJob: (text, format) => call('POST', '/v1/job-import', { text, format }),
  text: (url) => call('GET', url),
};

// Split an error detail into [{loc, msg}]: "3 problems:\n  loc: msg\n..." or "loc: msg" (the
// planner's messages start with the field they concern, e.g. "waypoints[3].noa: ...").
export function problems(detail) {
  if (Array.isArray(detail)) {   // FastAPI request validation (the body's shape)
    return detail.map((e) => ({ loc: (e.loc || []).filter((x) => x !== 'body').join('.'), msg: e.msg }));
  }
  const text = String(detail);
  const lines = /^\d+ problems:\n/.test(text) ? text.split('\n').slice(1).map((l) => l.trim()).filter(Boolean) : [text];
  return lines.map((line) => {
    let rest = line.replace(/^waypoints: (?=waypoints\[)/, '');
    const m = rest.match(/^([A-Za-z_][\w.]*(?:\[\d+\][\w.]*)*(?:\[\d+\])?):\s/);
    return m ? { loc: m[1], msg: rest.slice(m[0].length) } : { loc: '', msg: line };
  });
}

// Where a location points: {wp: index or null, field: 'xyz'|'orient'|'motion'|'fj'|'pl'|..., top: first part}.
export function target(loc) {
  const m = loc.match(/^waypoints\[(\d+)\](?:\.(\w+))?/);
  if (m) {
    const f = m[2] || '';
    const field = f.startsWith('xyz') ? 'xyz' : ['noa', 'rpy_deg', 'quat_wxyz', 'approach'].includes(f) ? 'orient'
      : ['motion', 'fj', 'pl'].includes(f) ? f : 'row';
    return { wp: Number(m[1]), field, top: 'waypoints' };
  }
  return { wp: null, field: null, top: loc.split(/[.[]/)[0] };
}
