"""SceneError: the one exception of a scene that cannot be run (its own module, so that every
module of the scene package can raise it without importing the others)."""


class SceneError(ValueError):
    """A scene that cannot be run: unknown keys, missing keys, bad values (each named)."""
