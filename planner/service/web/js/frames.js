// Rotations and poses in the planner's conventions (kinematics/transforms.py):
// rpy_deg = (roll, pitch, yaw), R = Rz(yaw) Ry(pitch) Rx(roll); noa = the columns of R;
// quat_wxyz = (w, x, y, z). Matrices are row-major nested arrays R[i][j]; T is 4x4.

const D2R = Math.PI / 180;

export function rpyToMatrix([r, p, y]) {
  const [cr, sr, cp, sp, cy, sy] = [Math.cos(r * D2R), Math.sin(r * D2R), Math.cos(p * D2R), Math.sin(p * D2R), Math.cos(y * D2R), Math.sin(y * D2R)];
  return [
    [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
    [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
    [-sp, cp * sr, cp * cr],
  ];
}

export function matrixToRpy(R) {   // pitch in [-90, 90]; at the gimbal lock everything goes to yaw
  const pitch = Math.asin(Math.max(-1, Math.min(1, -R[2][0])));
  if (Math.hypot(R[0][0], R[1][0]) < 1e-12) return [0, pitch / D2R, Math.atan2(-R[0][1], R[1][1]) / D2R];
  return [Math.atan2(R[2][1], R[2][2]) / D2R, pitch / D2R, Math.atan2(R[1][0], R[0][0]) / D2R];
}

export function quatToMatrix([w, x, y, z]) {
  return [
    [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
    [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
    [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
  ];
}

export const noaToMatrix = ({ n, o, a }) => [0, 1, 2].map((i) => [n[i], o[i], a[i]]);
export const matrixToNoa = (R) => ({ n: R.map((r) => r[0]), o: R.map((r) => r[1]), a: R.map((r) => r[2]) });

// The rotation of a waypoint/pose object (noa | rpy_deg | quat_wxyz; identity when none).
export function rotationOf(p) {
  if (p.noa) return noaToMatrix(p.noa);
  if (p.rpy_deg) return rpyToMatrix(p.rpy_deg);
  if (p.quat_wxyz) return quatToMatrix(p.quat_wxyz);
  return [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
}

// 4x4 in metres from {xyz_mm, rotation}.
export function poseMatrix(p) {
  const R = rotationOf(p);
  const t = (p.xyz_mm || [0, 0, 0]).map((v) => v / 1000);
  return [[...R[0], t[0]], [...R[1], t[1]], [...R[2], t[2]], [0, 0, 0, 1]];
}

export function mul(A, B) {
  return A.map((row) => B[0].map((_, j) => row.reduce((s, a, k) => s + a * B[k][j], 0)));
}

export function inv(T) {   // rigid transform
  const R = [0, 1, 2].map((i) => [0, 1, 2].map((j) => T[j][i]));
  const t = [0, 1, 2].map((i) => -(R[i][0] * T[0][3] + R[i][1] * T[1][3] + R[i][2] * T[2][3]));
  return [[...R[0], t[0]], [...R[1], t[1]], [...R[2], t[2]], [0, 0, 0, 1]];
}
