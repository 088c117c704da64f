"""The one error type for bad user input, shared by the scene and the geometry."""

__all__ = ["SceneError"]


class SceneError(ValueError):
    """An invalid value. The message names the key, the value and what is allowed."""
