"""Simulated robots: ``actuate(command)`` moves the camera; no servo logic here."""
