"""A CPU Gaussian-splatting renderer (gsplat on CUDA when present) and pictures of avatars."""

from faceparts_pipeline.render.camera import Camera, look_at, orbit_camera, standard_views
from faceparts_pipeline.render.renderer import Image, render
from faceparts_pipeline.render.splats import Splats, splats_from_table

__all__ = ["Camera", "Image", "Splats", "look_at", "orbit_camera", "render", "splats_from_table", "standard_views"]
