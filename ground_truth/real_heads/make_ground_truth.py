"""Hand-made ground truth for the two real LAM heads: one part label per Gaussian, from polygons drawn on renders.

Each ``polygons/<head>/<view>.json`` holds a camera (yaw/pitch around the head's centre), a level, a default
label and polygons in that view's pixel coordinates, each with a label and optionally a colour rule
(``where``: bounds on luma, saturation, greenness, ...). The head is composited front to back exactly as the
project's CPU renderer does it; every pixel hands its weight (alpha x transmittance) of each Gaussian to the
last polygon holding that pixel whose colour rule the Gaussian meets, else to the view's default. So a Gaussian
votes only as much as the view shows of it, and hidden ones do not vote. Coarse views (the whole head)
decide hair / clothing / skin; fine views (close-ups of the face) override with brows, eyes, lips, beard and
mustache where their votes beat "keep". An "ignore" polygon abstains; a fine view whose default is "ignore"
speaks only inside its polygons (a close-up drawn round one feature, e.g. a brow's tail seen from the side).
The eyeballs (the two small connected components of the FLAME-topology mesh, the same vertex sets on both heads)
are eyes where no view shows them; every other Gaussian that no view shows takes the label most of its 8 nearest
shown neighbours hold.

    python ground_truth/real_heads/make_ground_truth.py [--realdata ../shared/realdata] [--out DIR] [--pictures DIR]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import scipy.sparse as sp
import torch
from matplotlib.path import Path as PolygonPath
from PIL import Image
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo.avatars import GROUND_TRUTH_PARTS
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam import read_lam
from faceparts_pipeline.render import Camera, look_at, render, splats_from_table
from faceparts_pipeline.render.pictures import PART_COLOURS, contact_sheet, label_colours
from faceparts_pipeline.render.projection import project
from faceparts_pipeline.render.rasterize import TILE, bin_gaussians
from faceparts_pipeline.render.splats import Splats
from faceparts_pipeline.render.visibility import composite_votes, footprint

HERE = Path(__file__).resolve().parent
PROJECT = HERE.parents[1]
POLYGONS = HERE / "polygons"
HEADS = {"lam_nyx": "lam_nyx.zip", "lam_p2-1": "lam_p2-1.zip"}
PARTS = tuple(GROUND_TRUTH_PARTS)  # the demo heads' part vocabulary
KEEP = "keep"  # a fine view's vote for "leave the coarse label"
IGNORE = "ignore"  # a polygon where the view has no say (it cannot tell, e.g. neck from collar, brows seen edge-on)
MIN_SEEN = 0.1  # a Gaussian of which no view shows at least this share is "seen in no view"
NEIGHBOURS = 8  # seen neighbours that vote for a Gaussian seen in no view
REMOVAL_GROUPS = {  # what removal_sheet takes away, row by row
    "brows": ("left_eyebrow", "right_eyebrow"),
    "eyes": ("left_eye", "right_eye"),
    "lips, beard, mustache": ("lips", "beard", "mustache"),
}
SHEET_VIEWS = ["front", "left34", "right34", "back", "face_front", "face_below"]  # the summary picture
COLOUR_RULES = ("luma", "r", "g", "b", "saturation", "green")  # what a polygon's "where" may bound


@dataclass(frozen=True)
class Head:
    """What labelling needs of an avatar: its Gaussians in world space and its neutral mesh."""

    name: str
    splats: Splats
    rgb: np.ndarray  # (N, 3) in 0..1
    faces: np.ndarray  # (F, 3)
    vertices: np.ndarray  # (V, 3) neutral mesh, V == N (one Gaussian per vertex)

    @property
    def positions(self) -> np.ndarray:
        """Gaussian centres ``(N, 3)`` in world space (metres)."""
        return self.splats.means.numpy().astype(np.float64)

    @property
    def centre(self) -> np.ndarray:
        """Centre of the mesh's bounding box: where every view's camera aims."""
        return (self.vertices.min(0) + self.vertices.max(0)) / 2.0


def load_head(archive: Path, name: str) -> Head:
    """Read a LAM archive with the project's reader, at its neutral timestep (Gaussian i sits on mesh vertex i)."""
    table, rig = read_lam(archive, timesteps=1, avatar_id=name)
    vertices = rig.vertices_at(rig.neutral_timestep).astype(np.float64)
    if len(table) != len(vertices):
        raise AvatarInputError(
            archive, "offset.ply", f"expected one Gaussian per mesh vertex ({len(vertices)}), found {len(table)}"
        )
    world = globalize(table, rig, rig.neutral_timestep)
    rgb = np.clip(gt.rgb_from_dc(world[gt.F_DC].to_numpy(np.float64)), 0.0, 1.0)
    return Head(name, splats_from_table(world), rgb, np.asarray(rig.faces, np.int64), vertices)


def view_camera(spec: dict, centre: np.ndarray) -> Camera:
    """The pinhole camera of a view: yaw/pitch (degrees) around the head centre, 0/0 = facing the face (+z)."""
    yaw, pitch = np.deg2rad(spec["yaw"]), np.deg2rad(spec["pitch"])
    size, fov = int(spec.get("size", 512)), float(spec["fov"])
    target = centre + np.asarray(spec.get("target", (0.0, 0.0, 0.0)), dtype=np.float64)
    eye = target + spec["distance"] * np.array([np.sin(yaw) * np.cos(pitch), np.sin(pitch), np.cos(yaw) * np.cos(pitch)])
    up = (0.0, 1.0, 0.0) if abs(spec["pitch"]) < 75 else (0.0, 0.0, -1.0 if spec["pitch"] > 0 else 1.0)
    focal = 0.5 * size / np.tan(0.5 * np.deg2rad(fov))
    return Camera(size, size, focal, focal, size / 2.0, size / 2.0, look_at(eye, target, up))


def view_votes(head: Head, view: dict, colour: dict[str, np.ndarray], labels: tuple[str, ...]) -> np.ndarray:
    """Votes ``(N, len(labels))`` of one view: the share of each Gaussian the image shows inside each label's polygons."""
    source = view["source"]
    camera = view_camera(view["camera"], head.centre)
    index = {name: i for i, name in enumerate(labels)}
    polygons = view.get("polygons", [])
    rows, cols = np.mgrid[0 : camera.height, 0 : camera.width]
    centres = np.stack([cols.ravel() + 0.5, rows.ravel() + 0.5], axis=1)
    inside = np.zeros((len(polygons), camera.height, camera.width), dtype=np.bool_)
    rule_ok = np.zeros((len(head.rgb), len(polygons)), dtype=np.bool_)
    polygon_label = np.zeros(len(polygons), dtype=np.int64)
    for k, polygon in enumerate(polygons):
        if polygon.get("label") not in (*index, IGNORE):
            raise AvatarInputError(
                source, f"polygons[{k}].label", f"expected one of {(*labels, IGNORE)}, found {polygon.get('label')!r}"
            )
        points = np.asarray(polygon.get("points", []), dtype=np.float64)
        if points.ndim != 2 or points.shape[1:] != (2,) or len(points) < 3:
            raise AvatarInputError(source, f"polygons[{k}].points", "expected at least three [x, y] pixel points")
        inside[k] = PolygonPath(points).contains_points(centres).reshape(camera.height, camera.width)
        rule_ok[:, k] = _meets(polygon.get("where", {}), colour, source)
        polygon_label[k] = index.get(polygon["label"], -1)  # ignore: no vote there
    default = view.get("default") or KEEP
    if default not in (*index, IGNORE):
        raise AvatarInputError(source, "default", f"expected one of {(*labels, IGNORE)} or null, found {default!r}")
    with torch.no_grad():
        p = project(head.splats, camera)
    picked = p.index.numpy()
    xy = p.xy.numpy().astype(np.float64)
    radius = p.radius.numpy().astype(np.float64)
    order = np.argsort(p.depth.numpy(), kind="stable").astype(np.int64)
    conic = p.conic.numpy().astype(np.float64)
    offsets, ids = bin_gaussians(xy.astype(np.float32), radius.astype(np.float32), order, camera.width, camera.height, TILE)
    votes = np.zeros((len(head.rgb), len(labels)))
    shown = composite_votes(
        offsets,
        ids,
        xy,
        conic,
        radius,
        p.opacity.numpy().astype(np.float64),
        camera.width,
        camera.height,
        TILE,
        inside,
        rule_ok[picked],
        polygon_label,
        index.get(default, -1),  # "ignore": pixels outside the polygons do not vote (a close-up of one feature)
        len(labels),
    )
    # the share of each Gaussian the image shows: its weights over its whole footprint
    votes[picked] = shown / np.maximum(footprint(p.opacity.numpy().astype(np.float64), conic), 1e-12)[:, None]
    return votes * float(view.get("weight", 1.0))


def colour_features(rgb: np.ndarray) -> dict[str, np.ndarray]:
    """Per-Gaussian colour numbers that polygons' ``where`` rules bound (luma, channels, saturation, greenness)."""
    return {
        "luma": rgb @ np.array([0.299, 0.587, 0.114]),
        "r": rgb[:, 0],
        "g": rgb[:, 1],
        "b": rgb[:, 2],
        "saturation": rgb.max(1) - rgb.min(1),
        "green": rgb[:, 1] - rgb[:, 0],
    }


def _meets(rule: dict | list, colour: dict[str, np.ndarray], source: str) -> np.ndarray:
    """Which Gaussians meet a polygon's colour rule: a dict of bounds (all must hold) or a list of such dicts (any)."""
    if isinstance(rule, list):
        ok = np.zeros(len(colour["luma"]), dtype=bool)
        for alternative in rule:
            ok |= _meets(alternative, colour, source)
        return ok
    ok = np.ones(len(colour["luma"]), dtype=bool)
    for key, bound in rule.items():
        feature, _, side = key.rpartition("_")
        if feature not in COLOUR_RULES or side not in ("min", "max"):
            raise AvatarInputError(
                source, f"where.{key}", f"expected <feature>_min or <feature>_max, feature one of {COLOUR_RULES}"
            )
        ok &= colour[feature] >= bound if side == "min" else colour[feature] <= bound
    return ok


def load_views(head: str, folder: Path = POLYGONS) -> dict[str, dict]:
    """The views of one head, by name, sorted (so the votes add up in the same order on every run)."""
    files = sorted((folder / head).glob("*.json"))
    if not files:
        raise AvatarInputError(folder / head, None, "expected polygon files <view>.json for this head")
    views = {}
    for path in files:
        view = json.loads(path.read_text())
        if view.get("level") not in ("coarse", "fine"):
            raise AvatarInputError(path, "level", f"expected 'coarse' or 'fine', found {view.get('level')!r}")
        if view["level"] == "coarse" and (
            view.get("default") not in PARTS or any(q.get("label") == KEEP for q in view.get("polygons", []))
        ):
            raise AvatarInputError(path, "default", f"expected a coarse view to default to a part and never to say {KEEP!r}")
        camera = view.get("camera")
        missing = [k for k in ("yaw", "pitch", "distance", "fov") if not isinstance(camera, dict) or k not in camera]
        if missing:
            raise AvatarInputError(path, "camera", f"expected yaw, pitch, distance and fov (degrees, metres), missing {missing}")
        views[path.stem] = {**view, "source": str(path)}
    return views


def eyeballs(head: Head) -> dict[str, np.ndarray]:
    """The two eyeball vertex sets (connected components of the mesh besides the head), named by side (+x is left)."""
    n = len(head.vertices)
    edges = np.concatenate([head.faces[:, [0, 1]], head.faces[:, [1, 2]], head.faces[:, [2, 0]]])
    graph = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    count, component = connected_components(graph, directed=False)
    sizes = np.bincount(component)
    if count != 3:
        raise AvatarInputError(head.name, "skin.glb", f"expected a head and two eyeballs (3 mesh components), found {count}")
    small = [c for c in np.argsort(-sizes)[1:]]
    sides = {}
    for c in small:
        members = np.flatnonzero(component == c)
        sides["left_eye" if head.vertices[members, 0].mean() > 0 else "right_eye"] = members
    if set(sides) != {"left_eye", "right_eye"}:
        raise AvatarInputError(head.name, "skin.glb", "expected one eyeball on each side of x = 0")
    return sides


def label_head(head: Head, views: dict[str, dict]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """One part per Gaussian, and each view's per-Gaussian weight (how much of it that view shows)."""
    colour = colour_features(head.rgb)
    labels_and_keep = (*PARTS, KEEP)
    coarse = np.zeros((len(head.rgb), len(labels_and_keep)))
    fine = np.zeros_like(coarse)
    best_coarse, best_fine = np.zeros(len(head.rgb)), np.zeros(len(head.rgb))
    shown = {}
    for name, view in views.items():
        votes = view_votes(head, view, colour, labels_and_keep)
        shown[name] = votes[:, : len(PARTS)].sum(1) if view["level"] == "coarse" else votes.sum(1)
        if view["level"] == "coarse":
            coarse += votes
            best_coarse = np.maximum(best_coarse, shown[name])
        else:
            fine += votes
            best_fine = np.maximum(best_fine, shown[name])
    parts = len(PARTS)  # a coarse view's default cannot be "keep"; only the parts' columns decide
    labels = np.array([PARTS[i] for i in coarse[:, :parts].argmax(1)], dtype=object)
    known = best_coarse >= MIN_SEEN
    fine_label = np.array([labels_and_keep[i] for i in fine.argmax(1)], dtype=object)
    override = (best_fine >= MIN_SEEN) & (fine_label != KEEP)
    labels[override] = fine_label[override]
    known |= override
    for side, members in eyeballs(head).items():  # the hidden part of an eyeball is eye; what shows is as voted
        hidden = members[~known[members]]
        labels[hidden] = side
        known[hidden] = True
    if not known.all():
        _, nearest = cKDTree(head.positions[known]).query(head.positions[~known], k=NEIGHBOURS)
        pool = labels[known][nearest]
        labels[~known] = [_majority(row) for row in pool]
    return labels.astype(str), shown


def _majority(row: np.ndarray) -> str:
    values, counts = np.unique(row, return_counts=True)
    best = counts == counts.max()
    return str(row[np.isin(row, values[best])][0])  # ties: the nearest of the tied labels


def ground_truth_table(labels: np.ndarray) -> pa.Table:
    """The table written to disk: ``gaussian`` int32 0..N-1 and ``part`` string."""
    return pa.table(
        {"gaussian": pa.array(np.arange(len(labels), dtype=np.int32)), "part": pa.array(labels.tolist(), pa.string())}
    )


def write_table(table: pa.Table, path: Path) -> None:
    """Write atomically: a temporary name, then a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp, compression="zstd", use_dictionary=["part"], column_encoding={"gaussian": "DELTA_BINARY_PACKED"})
    tmp.replace(path)


def check_sheet(head: Head, labels: np.ndarray, views: dict[str, dict], names: list[str], size: int = 256) -> Image.Image:
    """The head as rendered (top row) and coloured by part (bottom row) in the named views, with a legend."""
    colours = label_colours(labels, PART_COLOURS)
    plain, coloured = [], []
    for name in names:
        spec = {**views[name]["camera"], "size": size}
        camera = view_camera(spec, head.centre)
        plain.append(render(head.splats, camera, backend="cpu").to_uint8())
        coloured.append(render(head.splats.with_colours(colours), camera, backend="cpu").to_uint8())
    present = {part: PART_COLOURS[part] for part in PARTS if part in set(labels)}
    return contact_sheet([plain, coloured], ["render", "parts"], names, f"{head.name}: ground truth", present)


def removal_sheet(head: Head, labels: np.ndarray, views: dict[str, dict], names: list[str], size: int = 256) -> Image.Image:
    """The head rendered whole and without each facial part: what a part's labels miss is left standing (a brow tail,
    a lash line), what they take too much of leaves holes in the skin."""
    rows, titles = [], []
    for title, drop in (("render", ()), *((f"without {name}", parts) for name, parts in REMOVAL_GROUPS.items())):
        keep = np.flatnonzero(~np.isin(labels, drop))
        splats = head.splats.subset(keep) if drop else head.splats
        cameras = [view_camera({**views[n]["camera"], "size": size}, head.centre) for n in names]
        rows.append([render(splats, camera, backend="cpu").to_uint8() for camera in cameras])
        titles.append(title)
    return contact_sheet(rows, titles, names, f"{head.name}: ground truth parts removed", {})


def make(realdata: Path, out: Path, heads: tuple[str, ...] = tuple(HEADS), pictures: Path | None = None) -> dict[str, np.ndarray]:
    """Label every head in ``realdata`` and write ``<out>/<head>.parquet`` (and check sheets to ``pictures``)."""
    result = {}
    for name in heads:
        archive = realdata / HEADS[name]
        if not archive.exists():
            raise AvatarInputError(archive, None, f"expected the LAM archive of {name}")
        head, views = load_head(archive, name), load_views(name)
        labels, _ = label_head(head, views)
        write_table(ground_truth_table(labels), out / f"{name}.parquet")
        counts = pd.Series(labels).value_counts()
        print(f"{name}: {len(labels)} Gaussians; " + ", ".join(f"{p} {counts.get(p, 0)}" for p in PARTS if p in counts))
        if pictures is not None:
            pictures.mkdir(parents=True, exist_ok=True)
            coarse = [v for v in views if views[v]["level"] == "coarse"]
            fine = [v for v in views if views[v]["level"] == "fine"]
            for group, names in (("head", coarse), ("face", fine)):
                check_sheet(head, labels, views, names).save(pictures / f"{name}_{group}.png")
            check_sheet(head, labels, views, SHEET_VIEWS, size=200).save(pictures / f"{name}_ground_truth.png", optimize=True)
            removal_sheet(head, labels, views, fine).save(pictures / f"{name}_removed.png")
        result[name] = labels
    return result


def main(argv: list[str] | None = None) -> None:
    """Command line: where the archives are, where the tables go, and optionally where the check pictures go."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--realdata", type=Path, default=PROJECT.parent / "shared" / "realdata")
    parser.add_argument("--out", type=Path, default=HERE)
    parser.add_argument("--head", action="append", choices=sorted(HEADS), help="only this head (repeatable)")
    parser.add_argument("--pictures", type=Path, default=None, help="also write check sheets (render vs parts) here")
    args = parser.parse_args(argv)
    make(args.realdata, args.out, tuple(args.head or HEADS), args.pictures)


if __name__ == "__main__":
    main()
