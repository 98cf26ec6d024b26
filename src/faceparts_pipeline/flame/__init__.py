"""FLAME-rigged avatars (GaussianAvatars): the user's FLAME model file, flame_param.npz, LBS, teeth."""
