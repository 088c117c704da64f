"""4x4 homogeneous transforms (column vectors) and unit quaternions."""
from .quaternion import Quaternion
from .transforms import (look_at, orthographic, perspective, rotate_x, rotate_y, rotate_z, scale, translate,
                         viewport)
from .vectors import normalized

__all__ = ["Quaternion", "rotate_x", "rotate_y", "rotate_z", "scale", "translate", "look_at", "perspective",
           "orthographic", "viewport", "normalized"]
