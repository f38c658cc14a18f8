"""A run built from a spec, logged, verified; the movement field."""
