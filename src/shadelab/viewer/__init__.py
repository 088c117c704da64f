"""The desktop viewer (PySide6): the only package of shadelab that imports Qt."""
