"""The uvs command line (the only click import)."""
