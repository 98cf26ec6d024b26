"""The built-in demo: a procedural parametric head, its motion rig, and synthetic avatars on it."""
