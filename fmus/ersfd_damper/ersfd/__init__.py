"""ersfd: elastic ring squeeze film damper (ERSFD) and plain finite-length SFD film models (SI)."""
