"""Run the face models over a set of renders: one row of readings per image, misses kept as misses."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from faceparts_pipeline.evaluate.face_models import ArcFaceOnnxIdentity, InceptionFeatures, MediaPipeFaceAnalysis, SFaceIdentity
from faceparts_pipeline.evaluate.protocol import IdentitySettings

READING_COLUMNS = ["key", "face_found", "identity", "landmarks_found", "blendshapes", "pose", "inception"]


@dataclass
class FaceModels:
    """The three models the metrics need, with the names the report prints."""

    identity: SFaceIdentity
    analysis: MediaPipeFaceAnalysis
    inception: InceptionFeatures

    @classmethod
    def load(cls, identity_settings: IdentitySettings | None = None) -> FaceModels:
        """SFace (or the user's ArcFace ONNX when ``arcface_onnx`` is set), MediaPipe and Inception."""
        settings = identity_settings or IdentitySettings()
        min_size, path = settings.min_face_size, settings.arcface_onnx
        identity = ArcFaceOnnxIdentity(path, min_size) if path else SFaceIdentity(min_size)
        return cls(identity, MediaPipeFaceAnalysis(), InceptionFeatures())

    def close(self) -> None:
        """Release MediaPipe's graph now (its finaliser fails when run at interpreter exit)."""
        self.analysis.close()

    def names(self) -> dict[str, str]:
        return {"ID": self.identity.name, "AED/APD": self.analysis.name, "FID/KID": self.inception.name}


def read_faces(images: Mapping[str, np.ndarray | Callable[[], Any]], models: FaceModels) -> pd.DataFrame:
    """Identity, blendshapes, pose and Inception features of every image (lists; None where not found).

    Each image is loaded once; Inception runs on batches of ``models.inception.batch_size`` images as
    they come (the same batches as over the whole set when the images share a size), so only one
    batch of pixels is held at a time however large the set.
    """
    rows, features, batch = [], [], []
    for key in tqdm(sorted(images), desc="evaluate: face models", unit="image"):
        image = images[key]() if callable(images[key]) else images[key]  # PartitionedDataset hands loaders
        rgb = np.asarray(image.convert("RGB") if hasattr(image, "convert") else image)
        rgb = np.ascontiguousarray(rgb[:, :, :3].astype(np.uint8))
        identity = models.identity.embed(rgb)
        analysis = models.analysis.analyse(rgb)
        rows.append(
            {
                "key": key,
                "face_found": identity is not None,
                "identity": None if identity is None else identity.astype(float).tolist(),
                "landmarks_found": analysis is not None,
                "blendshapes": None if analysis is None else analysis.blendshapes.tolist(),
                "pose": None if analysis is None else analysis.pose.tolist(),
            }
        )
        if batch and (len(batch) == models.inception.batch_size or batch[0].shape != rgb.shape):
            features.append(models.inception.features(batch))
            batch = []
        batch.append(rgb)
    if batch:
        features.append(models.inception.features(batch))
    table = pd.DataFrame(rows, columns=READING_COLUMNS[:-1])
    table["inception"] = [f.tolist() for f in np.concatenate(features)] if features else []
    return table[READING_COLUMNS]
