"""uvs: uncalibrated visual servoing after Spratling & Cipolla."""

__version__ = "0.1.0"
