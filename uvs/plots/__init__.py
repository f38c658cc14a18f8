"""Figures from logs and bench results (the only matplotlib import)."""
