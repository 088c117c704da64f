"""4x4 homogeneous transforms (column vectors), unit quaternions, the window mapping."""
from .quaternion import Quaternion
from .transforms import look_at, orthographic, perspective, scale, translate, window_from_ndc
from .vectors import normalized

__all__ = ["Quaternion", "scale", "translate", "look_at", "perspective", "orthographic", "window_from_ndc",
           "normalized"]
