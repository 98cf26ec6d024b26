"""faceparts-pipeline: FaceParts segmentation and part transfer for Gaussian head avatars."""

__version__ = "0.1.0"
