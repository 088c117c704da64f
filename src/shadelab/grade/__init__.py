"""The teacher's grader (``shadelab grade``): a rubric of image and mesh tests, references
rendered by shadelab, differences measured inside and outside the body, and a failing
image named after the nearest known mistake. Defines no numba kernel (kernel_cache.py's
NO_KERNELS): it only calls the Renderer and analysis/."""
from .rubric import Rubric, TestSpec, load_rubric, rubric_from_dict

__all__ = ["Rubric", "TestSpec", "load_rubric", "rubric_from_dict"]
