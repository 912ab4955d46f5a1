// The 3D view: the robot from its URDF (urdf-loader), a ghost arm, base and tool frames in
// distinct colours (paper Fig. 24), a floor grid, the targets with a drag gizmo, the TCP path.
// The scene is the robot base frame, in metres, z up.
// The cell (setCell, from POST /v1/cell): the job's obstacles, translucent, in the base frame
// (a box, cylinder or sphere as the planner checks it; a mesh as its bounding box), and the
// tool's collision shape on the URDF's link6.
// A target marked unreachable (setUnreachable) is drawn red. Dragging a target keeps it where
// it can be seen and reached: a move is cut short where the target would leave the view (its
// centre within CLAMP_NDC of the canvas edges) or the robot's reach sphere (radius reach_m about
// the base origin: the sum of the D-H lengths |a| + |b| and the tool, a bound no TCP exceeds).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { TransformControls } from 'three/addons/controls/TransformControls.js';
import URDFLoader from 'urdf-loader';

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const D2R = Math.PI / 180;
export const BASE_COLOURS = [0xe53935, 0x43a047, 0x1e63d6];   // x y z
export const TOOL_COLOURS = [0xff8f00, 0x8e24aa, 0x00acc1];   // n o a
export const TARGET_COLOURS = { selected: 0xffb300, other: 0x37474f, unreachable: 0xd93025 };
export const OBSTACLE_COLOURS = [0xf57c00, 0x8d6e63, 0x009688, 0xd81b60, 0x673ab7, 0x78909c];
export const TOOL_SHAPE_COLOUR = 0xfbc02d;
export const CLAMP_NDC = 0.92;   // a dragged target's centre stays inside 92 % of the canvas half-size

function triad(length, colours, radius) {
  const g = new THREE.Group();
  const dirs = [new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1)];
  dirs.forEach((d, i) => {
    const mat = new THREE.MeshBasicMaterial({ color: colours[i], depthTest: false, transparent: true });
    const shaft = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, length * 0.8, 8), mat);
    const head = new THREE.Mesh(new THREE.ConeGeometry(radius * 2.6, length * 0.2, 12), mat);
    shaft.position.y = length * 0.4;
    head.position.y = length * 0.9;
    const arm = new THREE.Group();
    arm.add(shaft, head);
    arm.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d);   // cylinders are along +y
    arm.renderOrder = 10;
    shaft.renderOrder = head.renderOrder = 10;
    g.add(arm);
  });
  return g;
}

function label(text, colour = '#1d2228') {
  const c = document.createElement('canvas');
  c.width = 64; c.height = 32;
  const ctx = c.getContext('2d');
  ctx.font = 'bold 22px sans-serif';
  ctx.fillStyle = colour;
  ctx.textAlign = 'center';
  ctx.fillText(text, 32, 24);
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
  s.scale.set(0.08, 0.04, 1);
  s.renderOrder = 11;
  return s;
}

function matrix4(T) {   // row-major 4x4 (nested) -> THREE.Matrix4
  const m = new THREE.Matrix4();
  m.set(...T[0], ...T[1], ...T[2], ...T[3]);
  return m;
}

// One cell shape of POST /v1/cell ({name, kind, T, dims_m, box_m}) as a mesh at its pose in its
// frame; three's cylinders are along y, the planner's along z.
function cellShape(s, colour, opacity) {
  let geom, offset = null;
  const d = s.dims_m;
  if (s.kind === 'box') geom = new THREE.BoxGeometry(d[0], d[1], d[2]);
  else if (s.kind === 'sphere') geom = new THREE.SphereGeometry(d[0], 24, 16);
  else if (s.kind === 'cylinder' || s.kind === 'capsule') {
    geom = s.kind === 'cylinder' ? new THREE.CylinderGeometry(d[0], d[0], d[1], 24) : new THREE.CapsuleGeometry(d[0], d[1], 8, 16);
    geom.rotateX(Math.PI / 2);
  } else {   // a mesh: its bounding box in its own frame
    const lo = s.box_m.min, hi = s.box_m.max;
    geom = new THREE.BoxGeometry(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    offset = [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2);
  }
  if (offset) geom.translate(...offset);
  const mesh = new THREE.Mesh(geom, new THREE.MeshPhongMaterial({ color: colour, transparent: opacity < 1, opacity, depthWrite: opacity >= 1 }));
  matrix4(s.T).decompose(mesh.position, mesh.quaternion, mesh.scale);
  mesh.userData = { cellName: s.name, kind: s.kind, dims_m: [...d], box_m: s.box_m || null };
  return mesh;
}

export class View {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xe9edf2);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
    this.camera.position.set(1.9, -1.6, 1.4);
    this.orbit = new OrbitControls(this.camera, this.renderer.domElement);
    this.orbit.target.set(0.2, 0, 0.5);
    this.orbit.addEventListener('change', () => this.render());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, -3, 4);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(4, 40, 0x8895a5, 0xc5ccd6);
    grid.rotation.x = Math.PI / 2;   // the XY plane (z up)
    this.scene.add(grid);
    this.baseFrame = triad(0.3, BASE_COLOURS, 0.006);
    this.scene.add(this.baseFrame);
    this.targets = new THREE.Group();
    this.scene.add(this.targets);
    this.gizmo = new TransformControls(this.camera, this.renderer.domElement);
    this.gizmo.setSize(0.8);
    this.gizmo.addEventListener('dragging-changed', (e) => { this.orbit.enabled = !e.value; });
    this.gizmo.addEventListener('change', () => this.render());
    this.gizmo.addEventListener('mouseDown', () => { this.dragStart = this.gizmo.object ? this.gizmo.object.position.clone() : null; });
    this.gizmo.addEventListener('objectChange', () => {
      const obj = this.gizmo.object;
      if (this.gizmo.mode === 'translate' && this.dragStart) this.clampMove(obj, this.dragStart);
      if (this.onGizmo) this.onGizmo(obj.userData.index, obj.matrixWorld);
    });
    this.reach_m = Infinity;
    this.unreachable = new Set();
    this.scene.add(this.gizmo.getHelper());
    this.path = null;
    this.arm = this.ghost = this.probe = null;
    this.cellGroup = new THREE.Group();
    this.scene.add(this.cellGroup);
    this.cell = null;
    this.toolShape = null;
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    if (!w || !h) return;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() {
    if (this._pending) return;
    this._pending = true;
    requestAnimationFrame(() => { this._pending = false; this.renderer.render(this.scene, this.camera); });
  }

  // The robot: urdfText from GET /v1/robots/{name}/urdf; urdfJointMap (6x6) maps controller
  // joints to URDF joint values; reach_m sizes the frames and the camera.
  setRobot(urdfText, urdfJointMap, reach_m) {
    for (const r of [this.arm, this.ghost]) if (r) this.scene.remove(r);
    const loader = new URDFLoader();
    this.jointMap = urdfJointMap;
    this.arm = loader.parse(urdfText);
    this.ghost = loader.parse(urdfText);
    this.probe = loader.parse(urdfText);   // never drawn: fkProbe()
    // The planner checks the limits; the drawing must show exactly the joints it is given (and
    // on coupled robots the URDF values are D-H variables, which the controller limits do not bound).
    for (const r of [this.arm, this.ghost, this.probe]) Object.values(r.joints).forEach((j) => { j.ignoreLimits = true; });
    this.ghost.traverse((o) => {
      if (o.isMesh) {
        o.material = new THREE.MeshPhongMaterial({ color: 0x4f8ef7, transparent: true, opacity: 0.35, depthWrite: false });
      }
    });
    this.ghost.visible = false;
    this.ghostDeg = null;
    const s = Math.max(0.4, reach_m);
    this.frameScale = s;
    if (this.toolFrame) this.toolFrame.removeFromParent();
    this.toolFrame = triad(0.12 * s, TOOL_COLOURS, 0.004 * s);
    this.arm.links.tcp.add(this.toolFrame);
    this.baseFrame.scale.setScalar(s);
    this.scene.add(this.arm, this.ghost);
    this.toolShape = null;
    this.setCell(this.cell);
    this.camera.position.set(1.3 * s, -1.1 * s, 0.9 * s);
    this.orbit.target.set(0.18 * s, 0, 0.44 * s);
    this.orbit.update();
    this.render();
  }

  // The cell of POST /v1/cell ({obstacles, tool}) or null: obstacles in the scene (the base
  // frame), the tool's shape on the arm's link6.
  setCell(cell) {
    this.cell = cell;
    this.cellGroup.clear();
    if (this.toolShape) { this.toolShape.removeFromParent(); this.toolShape = null; }
    if (cell) {
      cell.obstacles.forEach((o, k) => this.cellGroup.add(cellShape(o, OBSTACLE_COLOURS[k % OBSTACLE_COLOURS.length], 0.45)));
      if (cell.tool && this.arm && this.arm.links.link6) {
        this.toolShape = cellShape(cell.tool, TOOL_SHAPE_COLOUR, 0.8);
        this.arm.links.link6.add(this.toolShape);
      }
    }
    this.render();
  }

  // What the cell drawing holds (test hook): per shape its name, kind, sizes, parent (the scene
  // or the URDF link), world pose (row-major, m) and its geometry's bounding box in its own frame.
  cellInfo() {
    const shapes = [...this.cellGroup.children, ...(this.toolShape ? [this.toolShape] : [])];
    return shapes.map((m) => {
      m.updateMatrixWorld(true);
      const e = m.matrixWorld.elements;
      m.geometry.computeBoundingBox();
      const bb = m.geometry.boundingBox;
      return { ...m.userData, parent: m.parent === this.cellGroup ? 'base' : m.parent.name,
        T_world: [0, 1, 2, 3].map((i) => [0, 1, 2, 3].map((j) => e[j * 4 + i])),
        geometry_box: { min: bb.min.toArray(), max: bb.max.toArray() }, opacity: m.material.opacity, visible: m.visible };
    });
  }

  urdfValues(qDeg) {
    return this.jointMap.map((row) => row.reduce((acc, m, j) => acc + m * qDeg[j] * D2R, 0));
  }

  _pose(robot, qDeg) {
    const v = this.urdfValues(qDeg);
    v.forEach((x, i) => robot.setJointValue(`joint${i + 1}`, x));
    robot.updateMatrixWorld(true);
  }

  setArm(qDeg) {
    if (!this.arm) return;
    this.armDeg = [...qDeg];
    this._pose(this.arm, qDeg);
    this.render();
  }

  setGhost(qDeg) {
    if (!this.ghost) return;
    this.ghostDeg = qDeg ? [...qDeg] : null;
    this.ghost.visible = !!qDeg;
    if (qDeg) this._pose(this.ghost, qDeg);
    this.render();
  }

  // T_base_tcp (row-major, metres) of the URDF model for controller joints qDeg (test hook).
  fkProbe(qDeg) {
    this._pose(this.probe, qDeg);
    const e = this.probe.links.tcp.matrixWorld.elements;   // column-major
    return [0, 1, 2, 3].map((i) => [0, 1, 2, 3].map((j) => e[j * 4 + i]));
  }

  tcpOf(robot) {
    if (!robot) return null;
    robot.updateMatrixWorld(true);
    const p = new THREE.Vector3();
    robot.links.tcp.getWorldPosition(p);
    return [p.x, p.y, p.z];
  }

  // How far a target may lie outside the view and the reach sphere (0 inside both): the reach
  // excess as a fraction of reach_m plus the NDC excess beyond CLAMP_NDC (behind the camera: 1e3).
  outside(p) {
    const cam = this.camera;
    cam.updateMatrixWorld();
    const v = p.clone().applyMatrix4(cam.matrixWorldInverse);
    if (v.z > -cam.near) return 1e3;
    const s = p.clone().project(cam);
    const view = Math.max(0, Math.abs(s.x) - CLAMP_NDC, Math.abs(s.y) - CLAMP_NDC);
    const reach = Number.isFinite(this.reach_m) ? Math.max(0, p.length() - this.reach_m) / this.reach_m : 0;
    return view + reach;
  }

  // Cut a drag from `start` short where the target would leave the view or the reach (a target
  // already outside, typed there, may move back but not further out).
  clampMove(obj, start) {
    const end = obj.position.clone();
    const allowed = this.outside(start) + 1e-9;
    if (this.outside(end) <= allowed) return;
    let lo = 0, hi = 1;
    for (let k = 0; k < 40; k++) {
      const mid = (lo + hi) / 2;
      if (this.outside(start.clone().lerp(end, mid)) <= allowed) lo = mid; else hi = mid;
    }
    obj.position.copy(start.clone().lerp(end, lo));
    obj.updateMatrixWorld(true);
  }

  // Waypoint indices to draw red (no configuration inside the joint limits, or out of reach).
  setUnreachable(indices) {
    this.unreachable = new Set(indices);
    this.targets.children.forEach((g) => this.colourTarget(g));
    this.render();
  }

  colourTarget(g) {
    const i = g.userData.index;
    const bad = this.unreachable.has(i);
    const c = bad ? TARGET_COLOURS.unreachable : (i === this.selected ? TARGET_COLOURS.selected : TARGET_COLOURS.other);
    if (g.userData.dot) g.userData.dot.material.color.setHex(c);
    if (g.userData.ring) g.userData.ring.visible = bad;
  }

  // Screen point (CSS px, page coordinates) of waypoint i's target, and the canvas box (test hook).
  targetScreen(i) {
    const g = this.targets.children[i];
    if (!g || !g.visible) return null;
    const p = new THREE.Vector3();
    g.getWorldPosition(p);
    const r = this.renderer.domElement.getBoundingClientRect();
    const s = p.clone().project(this.camera);
    return { xy: [r.left + (s.x + 1) / 2 * r.width, r.top + (1 - s.y) / 2 * r.height], position_m: [p.x, p.y, p.z],
      canvas: { left: r.left, top: r.top, width: r.width, height: r.height },
      colour: g.userData.dot ? g.userData.dot.material.color.getHex() : null };
  }

  // Targets: base-frame 4x4 (row-major, m) per waypoint; the gizmo sits on `selected`.
  setTargets(Ts, selected) {
    this.targets.clear();
    this.selected = selected;
    const s = this.frameScale || 1;
    Ts.forEach((T, i) => {
      const g = new THREE.Group();
      if (T) {
        g.matrixAutoUpdate = true;
        matrix4(T).decompose(g.position, g.quaternion, g.scale);
        g.add(triad(0.07 * s, TOOL_COLOURS, 0.0025 * s));
        const dot = new THREE.Mesh(new THREE.SphereGeometry(0.008 * s, 12, 8),
          new THREE.MeshBasicMaterial({ color: TARGET_COLOURS.other, depthTest: false }));
        dot.renderOrder = 12;
        g.add(dot);
        const ring = new THREE.Mesh(new THREE.SphereGeometry(0.02 * s, 16, 12),   // a red halo around an unreachable target
          new THREE.MeshBasicMaterial({ color: TARGET_COLOURS.unreachable, transparent: true, opacity: 0.35, depthTest: false, depthWrite: false }));
        ring.renderOrder = 11;
        g.add(ring);
        g.userData.dot = dot;
        g.userData.ring = ring;
        const l = label(String(i + 1), i === selected ? '#c77800' : '#1d2228');
        l.position.set(0, 0, 0.035 * s);
        g.add(l);
      }
      g.userData.index = i;
      g.visible = !!T;
      this.colourTarget(g);
      this.targets.add(g);
    });
    const sel = this.targets.children[selected];
    if (sel && sel.visible) this.gizmo.attach(sel); else this.gizmo.detach();
    this.render();
  }

  setGizmoMode(mode) { this.gizmo.setMode(mode); this.gizmo.setSpace(mode === 'rotate' ? 'local' : 'world'); this.render(); }

  // The planned TCP path (base frame, mm), drawn as a line.
  setPath(xyzMm) {
    if (this.path) { this.scene.remove(this.path); this.path.geometry.dispose(); this.path = null; }
    if (!xyzMm || !xyzMm.length) { this.render(); return; }
    const g = new THREE.BufferGeometry().setFromPoints(xyzMm.map((p) => new THREE.Vector3(p[0] / 1000, p[1] / 1000, p[2] / 1000)));
    this.path = new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0xd81b60 }));
    this.scene.add(this.path);
    this.render();
  }
}

// Screen points (CSS px, page coordinates) of the gizmo's centre and of a point on its x arrow
// (TransformControls' picker spans 0..0.6 handle units along x; a unit is factor * size / 4).
View.prototype.gizmoHandle = function gizmoHandle() {
  const obj = this.gizmo.object;
  if (!obj) return null;
  const p = new THREE.Vector3();
  obj.getWorldPosition(p);
  const cam = this.camera;
  const factor = p.distanceTo(cam.position) * Math.min(1.9 * Math.tan(Math.PI * cam.fov / 360) / cam.zoom, 7);
  const unit = factor * this.gizmo.size / 4;
  const rect = this.renderer.domElement.getBoundingClientRect();
  const toScreen = (v) => { const s = v.clone().project(cam); return [rect.left + (s.x + 1) / 2 * rect.width, rect.top + (1 - s.y) / 2 * rect.height]; };
  // points on the rotate gizmo's ring about the target's own z axis (local space), at 45, 60, 75 deg
  // (away from where the x and y rings cross it)
  const q = new THREE.Quaternion();
  obj.getWorldQuaternion(q);
  const ring = (deg) => toScreen(p.clone().add(new THREE.Vector3(0.5 * unit * Math.cos(deg * Math.PI / 180),
    0.5 * unit * Math.sin(deg * Math.PI / 180), 0).applyQuaternion(q)));
  return { centre: toScreen(p), xArrow: toScreen(p.clone().add(new THREE.Vector3(0.45 * unit, 0, 0))), xAxisEnd: toScreen(p.clone().add(new THREE.Vector3(0.9 * unit, 0, 0))),
    zRing: [ring(45), ring(60), ring(75)] };
};
