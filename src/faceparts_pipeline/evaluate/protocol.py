"""Which transfers the evaluation renders, at which timestamps and views (paper: "Experiments").

Every chosen segment of a semantic class goes to every other avatar. Two kinds of pair bracket the
transfers in the report: ``control`` (an avatar against itself: ID 1, AED = APD = FID = 0) and
``reference`` (an avatar against a different avatar: how far apart two identities score).
"""

from __future__ import annotations

from typing import Any

import pandas as pd

# The paper's protocol and a quick one for the demo; ``evaluate.profile`` picks one and any other
# key under ``evaluate`` overrides it (kept here, not only in YAML, because ``--params
# evaluate.profile=paper`` replaces the whole ``evaluate`` mapping).
PROFILES: dict[str, dict[str, Any]] = {
    "quick": {
        "timesteps": 3,
        "views": {"front": [0.0, 0.0], "three_quarter": [30.0, 5.0]},
        "image_size": 224,
        "distance": 2.6,  # head sizes from the head centre
        "sources_per_class": 1,
        "targets_per_source": None,
    },
    "paper": {
        "timesteps": 20,
        "views": {"front": [0.0, 0.0], "left": [-30.0, 5.0], "right": [30.0, 5.0]},
        "image_size": 512,
        "distance": 2.6,  # head sizes from the head centre
        "sources_per_class": None,
        "targets_per_source": None,
    },
}
# paper's four classes; hair is the paper's feasibility check and can be added the same way
DEFAULT_CLASSES = {
    "beard": ["beard"],
    "eyebrows": ["left_eyebrow", "right_eyebrow"],
    "eyes": ["left_eye", "right_eye"],
    "mustache": ["mustache"],
}
DEFAULTS: dict[str, Any] = {
    "profile": "quick",
    "avatars": None,
    "classes": DEFAULT_CLASSES,
    "strategy": "replacement",
    "n": 2,
    "o": 0.3,
    "identity_model": {"arcface_onnx": None, "min_face_size": 32},
    "background": [1.0, 1.0, 1.0],
}
CONTROL, REFERENCE, TRANSFER = "control", "reference", "transfer"


def resolve_settings(params: dict[str, Any] | None) -> dict[str, Any]:
    """Defaults, then the chosen profile, then whatever ``params`` names explicitly."""
    params = {k: v for k, v in (params or {}).items() if v is not None}
    profile = str(params.get("profile", DEFAULTS["profile"]))
    if profile not in PROFILES:
        raise ValueError(f"evaluate parameter 'profile': expected one of {sorted(PROFILES)}, found {profile!r}")
    settings = {**DEFAULTS, **PROFILES[profile], **params, "profile": profile}
    settings["identity_model"] = {**DEFAULTS["identity_model"], **(params.get("identity_model") or {})}
    for key in ("timesteps", "image_size"):
        if int(settings[key]) < 1:
            raise ValueError(f"evaluate parameter '{key}': expected a positive integer, found {settings[key]!r}")
    if not settings["views"]:
        raise ValueError("evaluate parameter 'views': expected at least one view")
    return settings


def plan_pairs(avatar_ids: list[str], segments: dict[str, pd.DataFrame], settings: dict[str, Any]) -> list[dict[str, Any]]:
    """Transfers (class segments of a source onto each other avatar) plus control and reference pairs."""
    if len(avatar_ids) < 2:
        raise ValueError(f"evaluate: the protocol needs at least two avatars, found {avatar_ids}")
    plan: list[dict[str, Any]] = []
    for cls, wanted in settings["classes"].items():
        names = [wanted] if isinstance(wanted, str) else list(wanted)
        sources = [a for a in avatar_ids if set(names) & set(segments[a]["name"])]
        if settings.get("sources_per_class") is not None:
            sources = sources[: int(settings["sources_per_class"])]
        for source in sources:
            table = segments[source]
            chosen = table.loc[table["name"].isin(names), "segment_id"].tolist()
            targets = [a for a in avatar_ids if a != source]
            if settings.get("targets_per_source") is not None:
                targets = targets[: int(settings["targets_per_source"])]
            for target in targets:
                plan.append(
                    {
                        "name": f"{source}__{cls}__{target}",
                        "kind": TRANSFER,
                        "class": cls,
                        "source": source,
                        "segments": chosen,
                        "target": target,
                    }
                )
    if not any(p["kind"] == TRANSFER for p in plan):
        raise ValueError(f"evaluate: none of the avatars {avatar_ids} has a segment of the classes {dict(settings['classes'])}")
    for i, avatar in enumerate(avatar_ids):
        other = avatar_ids[(i + 1) % len(avatar_ids)]
        for kind, source, name in ((CONTROL, avatar, f"{avatar}__control"), (REFERENCE, other, f"{other}__reference__{avatar}")):
            plan.append({"name": name, "kind": kind, "class": kind, "source": source, "segments": [], "target": avatar})
    return plan


def edited_key(pair: dict[str, Any]) -> str:
    """Render-folder name of a pair's edited avatar: control and reference pairs reuse originals."""
    if pair["kind"] == TRANSFER:
        return f"edited/{pair['name']}"
    return f"original/{pair['source']}"


def frame_key(folder: str, timestep: int, view: str) -> str:
    """Partition key of one render."""
    return f"{folder}/t{timestep:03d}_{view}"
