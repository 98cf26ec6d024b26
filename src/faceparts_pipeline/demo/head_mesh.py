"""A procedural, parametric head mesh: head, neck, shoulders and two eyeballs, one topology.

The surface is a stack of horizontal rings (crown to shoulders) plus two UV-sphere eyeballs. Every
identity uses the same rows, columns and faces; identity parameters only move vertices. Face
features (nose, sockets, brows, lips, chin, cheeks, ears) are smooth height fields on the front.
Units are metres; y is up, +z is forward (the face looks along +z), +x is the subject's left,
as in FLAME.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

N_COLUMNS = 120
N_TOP = 36  # crown -> widest ring (polar angle 0..90 degrees)
N_LOWER = 36  # widest ring -> chin
N_UNDERCHIN = 6
N_NECK = 10
N_SHOULDER = 16
EYE_ROWS, EYE_COLUMNS = 12, 24
EYE_RADIUS = 0.0125
EYE_MAX_ANGLE = np.deg2rad(115.0)  # the eyeball's hidden back is left open


@dataclass(frozen=True)
class Identity:
    """Shape parameters of one demo head (metres unless noted)."""

    head_width: float = 0.079  # half-width of the skull
    head_depth_front: float = 0.092
    head_depth_back: float = 0.104
    crown_height: float = 0.115
    chin_drop: float = 0.10
    jaw_width: float = 0.76  # fraction of the skull half-width at the chin line
    chin: float = 0.010
    nose_length: float = 0.022
    nose_width: float = 0.010
    brow_ridge: float = 0.004
    eye_spacing: float = 0.032
    lip_fullness: float = 0.006
    cheek: float = 0.005
    shoulder_width: float = 0.19

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


EYE_LEVEL = 0.010
BROW_LEVEL = EYE_LEVEL + 0.023
NOSE_TIP = -0.030
MOUTH = -0.056
CHIN_LEVEL = -0.082


def sample_identity(rng: np.random.Generator) -> Identity:
    """A random but plausible identity around the default proportions."""
    base = Identity()
    jitter = {
        "head_width": 0.005,
        "head_depth_front": 0.005,
        "head_depth_back": 0.006,
        "crown_height": 0.006,
        "chin_drop": 0.006,
        "jaw_width": 0.05,
        "chin": 0.004,
        "nose_length": 0.005,
        "nose_width": 0.002,
        "brow_ridge": 0.0015,
        "eye_spacing": 0.0025,
        "lip_fullness": 0.0015,
        "cheek": 0.002,
        "shoulder_width": 0.015,
    }
    values = {k: float(getattr(base, k) + rng.uniform(-1, 1) * s) for k, s in jitter.items()}
    return Identity(**values)


def _gauss(x: np.ndarray, y: np.ndarray, cx: float, cy: float, sx: float, sy: float) -> np.ndarray:
    return np.exp(-(((x - cx) / sx) ** 2) - ((y - cy) / sy) ** 2)


def face_relief(x: np.ndarray, y: np.ndarray, ident: Identity) -> np.ndarray:
    """Forward (+z) displacement of the face surface at (x, y)."""
    d = np.zeros_like(x)
    # nose: a ridge growing from the bridge to the tip, then falling off under the tip
    bridge = EYE_LEVEL + 0.008
    t = np.clip((bridge - y) / (bridge - NOSE_TIP), 0.0, 1.0)
    height = ident.nose_length * (0.25 + 0.75 * t**1.3)
    height = np.where(y < NOSE_TIP, ident.nose_length * np.exp(-(((y - NOSE_TIP) / 0.0055) ** 2)), height)
    height = np.where(y > bridge, ident.nose_length * 0.25 * np.exp(-(((y - bridge) / 0.006) ** 2)), height)
    width = 0.006 + ident.nose_width * t
    d += height * np.exp(-((x / width) ** 2))
    for side in (-1.0, 1.0):
        d += 0.006 * _gauss(x, y, side * 0.012, NOSE_TIP + 0.003, 0.006, 0.006)  # nostril wings
        d -= 0.011 * _gauss(x, y, side * ident.eye_spacing, EYE_LEVEL, 0.017, 0.011)  # eye socket
        d += ident.brow_ridge * _gauss(x, y, side * ident.eye_spacing, BROW_LEVEL, 0.022, 0.006)
        d += ident.cheek * _gauss(x, y, side * 0.046, EYE_LEVEL - 0.024, 0.016, 0.014)
    d += ident.lip_fullness * _gauss(x, y, 0.0, MOUTH + 0.006, 0.021, 0.0045)  # upper lip
    d += ident.lip_fullness * 1.1 * _gauss(x, y, 0.0, MOUTH - 0.0065, 0.019, 0.005)  # lower lip
    d -= 0.003 * _gauss(x, y, 0.0, MOUTH, 0.024, 0.0016)  # mouth line
    d -= 0.003 * _gauss(x, y, 0.0, MOUTH - 0.016, 0.02, 0.004)  # groove under the lower lip
    d += ident.chin * _gauss(x, y, 0.0, CHIN_LEVEL, 0.02, 0.012)
    return d


def _ring(rx: float, rzf: float, rzb: float, y: float, z0: float, phi: np.ndarray, power: float = 2.0) -> np.ndarray:
    s, c = np.sin(phi), np.cos(phi)
    e = 2.0 / power
    sx = np.sign(s) * np.abs(s) ** e
    cz = np.sign(c) * np.abs(c) ** e
    rz = np.where(c >= 0, rzf, rzb)
    return np.stack([rx * sx, np.full_like(phi, y), z0 + rz * cz], axis=1)


def column_angles() -> np.ndarray:
    """Azimuths of the ring columns, denser at the front where the face needs detail."""
    u = 2 * np.pi * np.arange(N_COLUMNS) / N_COLUMNS
    return u - 0.45 * np.sin(u)


def _rings(ident: Identity) -> np.ndarray:
    phi = column_angles()
    rows: list[np.ndarray] = []
    for i in range(1, N_TOP + 1):  # skull, polar angle up to 90 degrees
        theta = 0.5 * np.pi * i / N_TOP
        rows.append(
            _ring(
                ident.head_width * np.sin(theta),
                ident.head_depth_front * np.sin(theta),
                ident.head_depth_back * np.sin(theta),
                ident.crown_height * np.cos(theta),
                0.0,
                phi,
            )
        )
    for i in range(1, N_LOWER + 1):  # lower head down to the chin line
        t = i / N_LOWER
        rows.append(
            _ring(
                ident.head_width * (1 - (1 - ident.jaw_width) * t**1.4),
                ident.head_depth_front * (1 - 0.24 * t**2),
                ident.head_depth_back * (1 - 0.36 * t**1.2),
                -ident.chin_drop * t,
                0.0,
                phi,
            )
        )
    chin_ring = rows[-1]
    neck_top_y = -ident.chin_drop - 0.014
    neck = dict(rx=0.056, rzf=0.05, rzb=0.052, z0=-0.012)
    for i in range(1, N_UNDERCHIN + 1):  # under the chin: fold in to the neck
        t = i / N_UNDERCHIN
        target = _ring(neck["rx"], neck["rzf"], neck["rzb"], neck_top_y, neck["z0"], phi)
        s = 0.5 - 0.5 * np.cos(np.pi * t)
        ring = (1 - s) * chin_ring + s * target
        ring[:, 1] = -ident.chin_drop + (neck_top_y + ident.chin_drop) * t**0.7
        rows.append(ring)
    neck_bottom_y = -0.16
    for i in range(1, N_NECK + 1):
        t = i / N_NECK
        rows.append(
            _ring(
                neck["rx"] + 0.004 * t, neck["rzf"], neck["rzb"], neck_top_y + (neck_bottom_y - neck_top_y) * t, neck["z0"], phi
            )
        )
    for i in range(1, N_SHOULDER + 1):  # shoulders and upper chest, sloping down to the sides
        t = i / N_SHOULDER
        spread = np.sqrt(np.sin(0.5 * np.pi * t))
        ring = _ring(
            0.056 + (ident.shoulder_width - 0.056) * spread,
            neck["rzf"] + 0.05 * spread,
            neck["rzb"] + 0.045 * spread,
            neck_bottom_y - 0.11 * t,
            neck["z0"] - 0.01 * spread,
            phi,
            power=2.0 + 1.5 * spread,
        )
        ring[:, 1] -= 0.035 * spread * np.abs(np.sin(phi)) ** 2
        rows.append(ring)
    grid = np.stack(rows)  # (rows, columns, 3)
    # face relief on the front of the head rows only
    head_rows = N_TOP + N_LOWER + N_UNDERCHIN
    head = grid[:head_rows]
    front = np.clip((np.cos(phi)[None, :] - 0.15) / 0.5, 0.0, 1.0) ** 2
    head[..., 2] += front * face_relief(head[..., 0], head[..., 1], ident)
    # ears: bumps on the sides at eye-to-nose height
    for side in (-1.0, 1.0):
        w = np.exp(-(((head[..., 1] - (EYE_LEVEL - 0.012)) / 0.02) ** 2) - ((head[..., 2] + 0.008) / 0.014) ** 2)
        w *= np.clip(side * np.sin(phi)[None, :], 0, 1) ** 8
        head[..., 0] += side * 0.012 * w
    return grid


def eye_center(ident: Identity, side: float) -> np.ndarray:
    """Centre of one eyeball: in the socket, its front just proud of the skin."""
    x = side * ident.eye_spacing
    skin_z = ident.head_depth_front * np.sqrt(max(1 - (x / ident.head_width) ** 2, 0.0))
    skin_z += float(face_relief(np.array([x]), np.array([EYE_LEVEL]), ident)[0])
    return np.array([x, EYE_LEVEL, skin_z + 0.0055 - EYE_RADIUS])


def _eyeball(center: np.ndarray) -> np.ndarray:
    alpha = EYE_MAX_ANGLE * np.arange(1, EYE_ROWS + 1) / EYE_ROWS
    beta = 2 * np.pi * np.arange(EYE_COLUMNS) / EYE_COLUMNS
    a, b = np.meshgrid(alpha, beta, indexing="ij")
    ring = np.stack([np.sin(a) * np.cos(b), np.sin(a) * np.sin(b), np.cos(a)], axis=-1) * EYE_RADIUS
    pole = np.array([[0.0, 0.0, EYE_RADIUS]])
    return np.concatenate([pole, ring.reshape(-1, 3)]) + center


def _grid_faces(n_rows: int, n_cols: int, offset: int) -> list[np.ndarray]:
    r, c = np.meshgrid(np.arange(n_rows - 1), np.arange(n_cols), indexing="ij")
    a = offset + r * n_cols + c
    b = offset + r * n_cols + (c + 1) % n_cols
    d = offset + (r + 1) * n_cols + c
    e = offset + (r + 1) * n_cols + (c + 1) % n_cols
    return [np.stack([a, d, b], -1).reshape(-1, 3), np.stack([b, d, e], -1).reshape(-1, 3)]


def _fan(pole: int, first: int, n_cols: int) -> np.ndarray:
    c = np.arange(n_cols)
    return np.stack([np.full(n_cols, pole), first + c, first + (c + 1) % n_cols], -1)


@dataclass(frozen=True)
class HeadMesh:
    """Vertices and faces of one identity, plus which part of the body each face belongs to."""

    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int64
    face_part: np.ndarray  # (F,) str: "head", "neck", "shoulders", "left_eye", "right_eye"
    vertex_part: np.ndarray  # (V,) str, same names


def build_head(ident: Identity) -> HeadMesh:
    """The head mesh of one identity; faces are identical for every identity."""
    grid = _rings(ident)
    n_rows = grid.shape[0]
    crown = np.array([[0.0, ident.crown_height, 0.0]])
    body = np.concatenate([crown, grid.reshape(-1, 3)])
    faces = [_fan(0, 1, N_COLUMNS)] + _grid_faces(n_rows, N_COLUMNS, 1)
    row_of_face = np.concatenate([np.zeros(N_COLUMNS, int)] + [np.repeat(np.arange(n_rows - 1), N_COLUMNS)] * 2)
    head_rows = N_TOP + N_LOWER + N_UNDERCHIN
    neck_rows = head_rows + N_NECK
    part = np.where(row_of_face < head_rows - 1, "head", np.where(row_of_face < neck_rows - 1, "neck", "shoulders"))
    vertex_rows = np.concatenate([[0], np.repeat(np.arange(n_rows), N_COLUMNS)])
    vpart = np.where(vertex_rows < head_rows, "head", np.where(vertex_rows < neck_rows, "neck", "shoulders"))
    vertices, parts, vparts = [body], [part], [vpart]
    offset = len(body)
    for side, name in ((1.0, "left_eye"), (-1.0, "right_eye")):
        eye = _eyeball(eye_center(ident, side))
        eye_faces = [_fan(offset, offset + 1, EYE_COLUMNS)] + _grid_faces(EYE_ROWS, EYE_COLUMNS, offset + 1)
        faces += eye_faces
        n = sum(len(f) for f in eye_faces)
        vertices.append(eye)
        parts.append(np.full(n, name))
        vparts.append(np.full(len(eye), name))
        offset += len(eye)
    return HeadMesh(
        vertices=np.concatenate(vertices),
        faces=np.concatenate(faces).astype(np.int64),
        face_part=np.concatenate(parts),
        vertex_part=np.concatenate(vparts),
    )
