"""The simulated world: camera, landmarks, plain and realistic rendering, the scene."""
