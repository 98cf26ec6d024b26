"""Per-frame scores and the paper's Table 1: per semantic class and overall, mean (std) across pairs."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from faceparts_pipeline.evaluate.distribution import frechet_distance, kernel_inception_distance
from faceparts_pipeline.evaluate.metrics import identity_similarity, mean_abs_distance
from faceparts_pipeline.evaluate.protocol import CONTROL, REFERENCE, TRANSFER, EvaluateSettings, edited_key

FRAME_COLUMNS = [
    "pair", "kind", "class", "source", "target", "frame", "id", "aed", "apd",
    "face_found_original", "face_found_edited", "landmarks_found_original", "landmarks_found_edited",
]  # fmt: skip
OVERALL = "Global Avg"
METRICS = ("aed", "apd", "id")


def _vector(value: Any) -> np.ndarray | None:
    return None if value is None or (isinstance(value, float) and np.isnan(value)) else np.asarray(value, dtype=np.float64)


def _folders(readings: pd.DataFrame) -> pd.Series:
    """The render folder of every reading: its key without the ``/t<t>_<view>`` frame name."""
    return readings["key"].str.rsplit("/", n=1).str[0]


def _by_folder(readings: pd.DataFrame) -> dict[str, dict[str, dict[str, Any]]]:
    """Readings grouped once: folder -> frame name -> reading."""
    grouped: dict[str, dict[str, dict[str, Any]]] = {}
    for row in readings.to_dict("records"):
        folder, frame = row["key"].rsplit("/", 1)
        grouped.setdefault(folder, {})[frame] = row
    return grouped


def frame_scores(plan: list[dict[str, Any]], readings: pd.DataFrame) -> pd.DataFrame:
    """ID, AED and APD of every pair at every (timestep, view) both renders share; NaN where a face was missed."""
    by_folder = _by_folder(readings)
    rows = []
    for pair in plan:
        originals = by_folder.get(f"original/{pair['target']}", {})
        edited = by_folder.get(edited_key(pair), {})
        for frame in sorted(set(originals) & set(edited)):
            o, e = originals[frame], edited[frame]
            rows.append(
                {
                    "pair": pair["name"],
                    "kind": pair["kind"],
                    "class": pair["class"],
                    "source": pair["source"],
                    "target": pair["target"],
                    "frame": frame,
                    "id": identity_similarity(_vector(o["identity"]), _vector(e["identity"])),
                    "aed": mean_abs_distance(_vector(o["blendshapes"]), _vector(e["blendshapes"])),
                    "apd": mean_abs_distance(_vector(o["pose"]), _vector(e["pose"])),
                    "face_found_original": bool(o["face_found"]),
                    "face_found_edited": bool(e["face_found"]),
                    "landmarks_found_original": bool(o["landmarks_found"]),
                    "landmarks_found_edited": bool(e["landmarks_found"]),
                }
            )
    return pd.DataFrame(rows, columns=FRAME_COLUMNS)


def _features(readings: pd.DataFrame, folders: list[str]) -> np.ndarray:
    mask = _folders(readings).isin(folders).to_numpy()
    return np.asarray(readings.loc[mask, "inception"].tolist(), dtype=np.float64)


def _row(label: str, frames: pd.DataFrame, plan: list[dict[str, Any]], readings: pd.DataFrame) -> dict[str, Any]:
    per_pair = frames.groupby("pair")[list(METRICS)].mean()  # mean over a pair's frames, then across pairs
    row: dict[str, Any] = {"segment": label, "pairs": int(frames["pair"].nunique()), "frames": len(frames)}
    for metric in METRICS:
        values = per_pair[metric].dropna()
        row[f"{metric}_mean"] = float(values.mean()) if len(values) else float("nan")
        row[f"{metric}_std"] = float(values.std(ddof=0)) if len(values) else float("nan")
    row["id_missed"] = int(frames["id"].isna().sum())
    row["aed_apd_missed"] = int(frames["aed"].isna().sum())
    names = set(frames["pair"])
    chosen = [p for p in plan if p["name"] in names]
    edited = _features(readings, list(dict.fromkeys(edited_key(p) for p in chosen)))
    original = _features(readings, list(dict.fromkeys(f"original/{p['target']}" for p in chosen)))
    # a reference row pools every avatar on both sides (each is some pair's source and another's
    # target), so a set-level FID would compare a set with itself: left out rather than reported as 0
    enough = len(edited) >= 2 and len(original) >= 2 and not all(p["kind"] == REFERENCE for p in chosen)
    row["fid"] = frechet_distance(edited, original) if enough else float("nan")
    row["kid"] = kernel_inception_distance(edited, original) if enough else float("nan")
    return row


def table1(frames: pd.DataFrame, readings: pd.DataFrame, plan: list[dict[str, Any]]) -> pd.DataFrame:
    """One row per transfer class, the overall average of all transfers, then the control and reference rows."""
    rows = []
    transfers = frames[frames["kind"] == TRANSFER]
    for cls in dict.fromkeys(transfers["class"]):
        rows.append(_row(cls, transfers[transfers["class"] == cls], plan, readings))
    if len(transfers):
        rows.append(_row(OVERALL, transfers, plan, readings))
    for kind, label in ((CONTROL, "control: same avatar"), (REFERENCE, "reference: other avatar")):
        subset = frames[frames["kind"] == kind]
        if len(subset):
            rows.append(_row(label, subset, plan, readings))
    return pd.DataFrame(rows)


def _cell(row: pd.Series, metric: str) -> str:
    mean, std = row[f"{metric}_mean"], row[f"{metric}_std"]
    return "n/a" if np.isnan(mean) else f"{mean:.3f} ({std:.3f})"


def table1_markdown(table: pd.DataFrame, models: dict[str, str], settings: EvaluateSettings) -> str:
    """The table as Markdown, with the models that produced each column and what was counted as missed."""
    protocol = settings.protocol
    lines = [
        "# Face-part transfer evaluation (paper Table 1 protocol)",
        "",
        f"Profile `{settings.profile}`: {protocol.timesteps} timestamps x {len(protocol.views)} views "
        f"({', '.join(protocol.views)}), {protocol.image_size} px renders; strategy {settings.strategy}.",
        "",
        "| Segment | AED ↓ | APD ↓ | ID ↑ | FID ↓ | KID ↓ | pairs | frames | missed (ID / AED,APD) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, row in table.iterrows():
        fid = "n/a" if np.isnan(row["fid"]) else f"{row['fid']:.3f}"
        kid = "n/a" if np.isnan(row["kid"]) else f"{row['kid']:.4f}"
        cells = [_cell(row, m) for m in METRICS]
        lines.append(
            f"| {row['segment']} | {' | '.join(cells)} | {fid} | {kid} | {row['pairs']} | {row['frames']} | "
            f"{row['id_missed']} / {row['aed_apd_missed']} |"
        )
    lines += [
        "",
        "Mean (std) across pairs of each pair's mean over its frames. FID/KID: edited renders against the",
        "unmodified targets' renders (KID is unbiased: values near 0, even below, mean indistinguishable).",
        "Control rows compare an avatar with itself, reference rows with another avatar (no set-level FID:",
        "both sides would hold the same avatars). A frame where a model finds no face is counted under",
        "*missed* and left out of that mean, never filled in.",
        "",
        "These are not the paper's models, so the scales differ from its Table 1:",
        "",
        *[f"- {metric}: {name}" for metric, name in models.items()],
        "- AED: mean |difference| of the 52 MediaPipe blendshapes; APD: mean |difference| of yaw, pitch, roll (radians).",
        "",
    ]
    return "\n".join(lines)
