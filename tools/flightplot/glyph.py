"""Small helicopter glyph (rotor disc, fuselage, tail boom and fin) posed by Euler angles.

Body frame per thesis ch. 3: x forward, y right, z down; NED position. Returned lines are in the
plot frame (East, North, Up) so they can be drawn directly in the 3-D and top views."""
import numpy as np


def dcm_nb(roll, pitch, yaw):
    """Body-to-NED rotation for ZYX Euler angles (rad)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.array([
        [cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy],
        [cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy],
        [-sp, sr * cp, cr * cp],
    ])


def _body_outline(size):
    """Glyph polylines in body axes, scaled so the rotor diameter is `size`."""
    r = 0.5 * size
    a = np.linspace(0.0, 2.0 * np.pi, 25)
    rotor = np.column_stack([r * np.cos(a), r * np.sin(a), np.full_like(a, -0.25 * r)])
    fuselage = np.array([[0.45 * r, 0, 0], [-0.25 * r, 0, 0]])
    boom = np.array([[-0.25 * r, 0, 0], [-1.1 * r, 0, 0]])
    fin = np.array([[-1.1 * r, 0, 0], [-1.2 * r, 0, -0.35 * r], [-1.0 * r, 0, 0]])
    mast = np.array([[0, 0, 0], [0, 0, -0.25 * r]])
    return {"rotor": rotor, "fuselage": fuselage, "boom": boom, "fin": fin, "mast": mast}


def glyph_lines_enu(pos_ned_m, roll, pitch, yaw, size):
    """Polylines (name, Nx3 East/North/Up array) of one glyph at pos_ned_m with the given attitude."""
    c_nb = dcm_nb(roll, pitch, yaw)
    out = []
    for name, pts_b in _body_outline(size).items():
        ned = pos_ned_m + pts_b @ c_nb.T
        out.append((name, np.column_stack([ned[:, 1], ned[:, 0], -ned[:, 2]])))
    return out
