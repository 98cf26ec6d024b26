"""A web viewer (viser) of the project's avatars, segments and transfers, read through its Kedro catalog."""

from faceparts_pipeline.viewer.catalog import ProjectCatalog, ViewerError
from faceparts_pipeline.viewer.server import check_port, start

__all__ = ["ProjectCatalog", "ViewerError", "check_port", "start"]
