"""The one exception hierarchy of uvs."""


class UvsError(Exception):
    """Base of every error uvs raises on purpose."""


class SpecError(UvsError):
    """A malformed experiment spec: names the file, the key path and the problem."""

    def __init__(self, path: str, key: str, problem: str):
        self.path, self.key, self.problem = path, key, problem
        where = f"{path}: {key}: " if key else f"{path}: "
        super().__init__(where + problem)


class TargetViewError(UvsError, ValueError):
    """The target view cannot be recorded (a landmark not visible, too small, or not told
    from its surroundings): the spec is valid but describes a scene that cannot be served."""
