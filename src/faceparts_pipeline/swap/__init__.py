"""Face swap: transplant segments between avatars of one mesh topology (paper: "Face Swap")."""
