"""4x4 transforms in the engine's convention: float32, used with column
vectors (``p_world = M @ p``), right-handed, +Y up, cameras looking down -Z,
and OpenGL's clip space (NDC depth from -1 at near to +1 at far)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError


def translation(offset) -> np.ndarray:
    """The matrix that moves points by ``offset`` (x, y, z)."""
    m = np.eye(4, dtype=np.float32)
    m[:3, 3] = offset
    return m


def scaling(factors) -> np.ndarray:
    """The matrix that scales by ``factors`` (a number or x, y, z)."""
    m = np.eye(4, dtype=np.float32)
    m[0, 0], m[1, 1], m[2, 2] = np.broadcast_to(np.asarray(factors, dtype=np.float32), (3,))
    return m


def rotation(axis, angle: float) -> np.ndarray:
    """Rotation by ``angle`` radians about ``axis``, counter-clockwise looking
    down the axis towards the origin (right-hand rule)."""
    a = np.asarray(axis, dtype=np.float64)
    length = np.linalg.norm(a)
    if length == 0:
        raise ConfigError("rotation axis has zero length")
    x, y, z = a / length
    c, s = np.cos(angle), np.sin(angle)
    t = 1 - c
    m = np.eye(4, dtype=np.float32)
    m[:3, :3] = [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
                 [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
                 [t * x * z - s * y, t * y * z + s * x, t * z * z + c]]
    return m


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """The view matrix (world to camera) of a camera at ``eye`` looking at
    ``target``: the camera's -Z points at the target, +Y is as close to ``up``
    as it can be. (Its 3-vectors in floats: it runs for every camera and
    light each frame, where NumPy's cross and norm cost more than the sums.)"""
    ex, ey, ez = np.asarray(eye, dtype=np.float64).reshape(3).tolist()
    tx, ty, tz = np.asarray(target, dtype=np.float64).reshape(3).tolist()
    ux, uy, uz = np.asarray(up, dtype=np.float64).reshape(3).tolist()
    fx, fy, fz = tx - ex, ty - ey, tz - ez
    length = math.sqrt(fx * fx + fy * fy + fz * fz)
    if length == 0:
        raise ConfigError("look_at: eye and target are the same point")
    fx, fy, fz = fx / length, fy / length, fz / length
    sx, sy, sz = fy * uz - fz * uy, fz * ux - fx * uz, fx * uy - fy * ux
    length = math.sqrt(sx * sx + sy * sy + sz * sz)
    if length < 1e-12:
        raise ConfigError("look_at: the up vector is parallel to the view direction",
                          hint="pick another up vector")
    sx, sy, sz = sx / length, sy / length, sz / length
    vx, vy, vz = sy * fz - sz * fy, sz * fx - sx * fz, sx * fy - sy * fx
    return np.array([[sx, sy, sz, -(sx * ex + sy * ey + sz * ez)],
                     [vx, vy, vz, -(vx * ex + vy * ey + vz * ez)],
                     [-fx, -fy, -fz, fx * ex + fy * ey + fz * ez],
                     [0.0, 0.0, 0.0, 1.0]], dtype=np.float32)


def perspective(fov_y: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL perspective projection: vertical field of view ``fov_y`` in
    radians, ``aspect`` = width / height, positive ``near`` < ``far`` in metres."""
    if not (0 < fov_y < np.pi) or aspect <= 0 or not (0 < near < far):
        raise ConfigError(f"perspective(fov_y={fov_y}, aspect={aspect}, near={near}, far={far}) is degenerate",
                          hint="need 0 < fov_y < pi, aspect > 0 and 0 < near < far")
    f = 1.0 / np.tan(fov_y / 2.0)
    m = np.zeros((4, 4), dtype=np.float32)
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def frustum(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """OpenGL's off-axis perspective (glFrustum): the window [left, right] x
    [bottom, top] on the near plane, looking down -Z."""
    if left == right or bottom == top or not (0 < near < far):
        raise ConfigError("frustum window has zero extent or near/far are not 0 < near < far")
    m = np.zeros((4, 4), dtype=np.float32)
    m[0, 0] = 2 * near / (right - left)
    m[1, 1] = 2 * near / (top - bottom)
    m[0, 2] = (right + left) / (right - left)
    m[1, 2] = (top + bottom) / (top - bottom)
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def orthographic(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """OpenGL orthographic projection of the box [left, right] x [bottom, top]
    x [-near, -far] in camera space."""
    if left == right or bottom == top or near == far:
        raise ConfigError("orthographic box has zero extent")
    m = np.eye(4, dtype=np.float32)
    m[0, 0] = 2.0 / (right - left)
    m[1, 1] = 2.0 / (top - bottom)
    m[2, 2] = -2.0 / (far - near)
    m[0, 3] = -(right + left) / (right - left)
    m[1, 3] = -(top + bottom) / (top - bottom)
    m[2, 3] = -(far + near) / (far - near)
    return m


def normal_matrix(model: np.ndarray) -> np.ndarray:
    """The 3x3 matrix that transforms normals under ``model`` (inverse transpose)."""
    return np.linalg.inv(np.asarray(model, dtype=np.float64)[:3, :3]).T.astype(np.float32)


def transform_points(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 matrix to (N, 3) points with the perspective divide."""
    p = np.asarray(points, dtype=np.float64)
    h = np.concatenate([p, np.ones((*p.shape[:-1], 1))], axis=-1) @ np.asarray(matrix, dtype=np.float64).T
    return h[..., :3] / h[..., 3:4]


# -- quaternions (x, y, z, w), glTF's order; batches have shape (..., 4) ----------

def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) in (x, y, z, w) order."""
    q = np.asarray(q, dtype=np.float64)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - 2 * (yy + zz)
    m[..., 0, 1] = 2 * (xy - wz)
    m[..., 0, 2] = 2 * (xz + wy)
    m[..., 1, 0] = 2 * (xy + wz)
    m[..., 1, 1] = 1 - 2 * (xx + zz)
    m[..., 1, 2] = 2 * (yz - wx)
    m[..., 2, 0] = 2 * (xz - wy)
    m[..., 2, 1] = 2 * (yz + wx)
    m[..., 2, 2] = 1 - 2 * (xx + yy)
    return m


def quaternion_from_matrix(m: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w), w >= 0, of a rotation matrix (the upper 3x3 of ``m``, which may
    be 4x4; without scale), by Shepperd's method: from the largest of the four diagonal combinations,
    so no division is by a small number."""
    r = np.asarray(m, dtype=np.float64)[:3, :3]
    trace = np.trace(r)
    candidates = np.array([r[0, 0], r[1, 1], r[2, 2], trace])
    k = int(np.argmax(candidates))
    if k == 3:
        s = 2.0 * np.sqrt(1.0 + trace)
        q = np.array([(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4])
    else:
        i, j, l = k, (k + 1) % 3, (k + 2) % 3
        s = 2.0 * np.sqrt(max(1.0 + r[i, i] - r[j, j] - r[l, l], 0.0))
        q = np.empty(4)
        q[i], q[j], q[l] = s / 4, (r[j, i] + r[i, j]) / s, (r[l, i] + r[i, l]) / s
        q[3] = (r[l, j] - r[j, l]) / s
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def decompose(matrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A local matrix without shear as glTF's (translation, rotation quaternion, scale)."""
    m = np.asarray(matrix, np.float64)
    scale = np.linalg.norm(m[:3, :3], axis=0)
    return m[:3, 3].copy(), quaternion_from_matrix(m[:3, :3] / np.where(scale > 0, scale, 1.0)), scale


def quaternion_from_axis_angle(axis, angle: float) -> np.ndarray:
    """The unit quaternion (x, y, z, w) of a rotation by ``angle`` radians about ``axis``."""
    a = np.asarray(axis, dtype=np.float64)
    length = np.linalg.norm(a)
    if length == 0:
        raise ConfigError("rotation axis has zero length")
    return np.concatenate([a / length * np.sin(angle / 2), [np.cos(angle / 2)]])


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (rotate by b, then by a) of (..., 4) quaternions."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def slerp(a: np.ndarray, b: np.ndarray, t) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions along the shorter
    arc (``b`` is negated when ``a . b < 0``), batched over leading axes."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)[..., None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0, -b, b)
    dot = np.abs(dot)
    close = dot > 0.9995  # nearly parallel: lerp and normalize avoids dividing by sin(0)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.where(close, 1.0, np.sin(theta))
    wa = np.where(close, 1 - t, np.sin((1 - t) * theta) / sin_theta)
    wb = np.where(close, t, np.sin(t * theta) / sin_theta)
    q = wa * a + wb * b
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def continuous_quaternions(rotations) -> np.ndarray:
    """Unit quaternions (K, ..., 4) with each key's sign chosen nearest the key before (q and -q are
    one rotation), so that interpolating between neighbours goes the short way; any axes between the
    keys' and the components' are tracks of their own (a skeleton's joints, in one step)."""
    keys = np.array(rotations, dtype=np.float64)
    turns = np.where(np.sum(keys[1:] * keys[:-1], axis=-1) < 0, -1.0, 1.0)  # a key against the one before
    signs = np.concatenate([np.ones((1,) + keys.shape[1:-1]), np.cumprod(turns, axis=0)])
    return keys * signs[..., None]


def compose_trs(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Local matrices T * R * S (glTF's order) for batches: translations (N, 3),
    quaternions (N, 4), scales (N, 3) give (N, 4, 4) float64."""
    translation = np.asarray(translation, dtype=np.float64)
    m = np.zeros(translation.shape[:-1] + (4, 4))
    m[..., :3, :3] = quaternion_to_matrix(rotation) * np.asarray(scale, dtype=np.float64)[..., None, :]
    m[..., :3, 3] = translation
    m[..., 3, 3] = 1.0
    return m

