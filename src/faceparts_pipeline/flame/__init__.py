"""FLAME-rigged avatars (GaussianAvatars): LBS, teeth and the rig; the files they read are :mod:`faceparts_pipeline.formats`."""
