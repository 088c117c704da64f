"""The reference of an image test: the scene rendered by shadelab at the submission's
size, its coverage, and (for a failing test) its float buffers and mistake variants.

Deterministic: the same scene and size give the same pixels (the renderer has no
randomness; its parallel passes write disjoint pixels). With a cache folder
(``--references DIR``) the image, the coverage and the variants are kept in
``DIR/<hash>.npz``, the hash over the scene's canonical TOML at that size and the
sources of shadelab's kernels (kernel_cache.sources_stamp), so a changed renderer never
serves an old reference.
"""
from __future__ import annotations

import hashlib
import io
from pathlib import Path

import numpy as np

from ..jit.kernel_cache import sources_stamp
from .mistakes import Context, variants

__all__ = ["Reference", "ReferenceMaker"]


class Reference:
    """One reference; ``buffers``, ``context`` and ``variants`` are made when first asked for."""

    def __init__(self, maker: "ReferenceMaker", scene, key: str, image: np.ndarray, mask: np.ndarray,
                 known: dict | None):
        self._maker, self.scene, self.key = maker, scene, key
        self.image, self.mask = image, mask
        self._variants = known
        self._shown = None  # the names of the variants this scene can tell from the reference
        self._context = None
        self.result = None  # the FrameResult with the float buffers (the probe reads it), made with the context

    @property
    def context(self) -> Context:
        if self._context is None:
            from ..pipeline.renderer import FrameRequest

            r = self._maker.renderer
            self.result = r.render_frame(r.frame_for(self.scene), FrameRequest(buffers=True))
            self._context = Context(self.scene, r, self.result.frame, self.result.buffers)
        return self._context

    @property
    def buffers(self) -> dict:
        return self.context.buffers

    def variants(self) -> dict[str, np.ndarray]:
        if self._variants is None:
            self._variants = variants(self.context)
            self._maker.save(self)
        return self._variants

    def shown_variants(self, visible: float, distance) -> set[str]:
        """The variants at least ``visible`` levels from the reference by ``distance``: the
        same for every submission, so measured once per reference (a class's submissions
        against one reference each measured every variant's distance again)."""
        if self._shown is None or self._shown[0] != visible:
            images = self.variants()
            self._shown = (visible, {n for n, image in images.items() if distance(self.image, image) >= visible})
        return self._shown[1]


class ReferenceMaker:
    """Renders references with one Renderer (kernels compiled once), cached in ``folder``."""

    def __init__(self, folder: str | Path | None = None):
        from ..pipeline.renderer import Renderer

        self.renderer = Renderer()
        self.folder = Path(folder) if folder is not None else None
        self._made: dict[str, Reference] = {}

    def key(self, scene) -> str:
        text = scene.to_toml() + "\0" + sources_stamp()
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]

    def reference(self, scene, width: int, height: int) -> Reference:
        sized = scene.updated({"render.width": width, "render.height": height})
        key = self.key(sized)
        if key in self._made:
            return self._made[key]
        ref = self._load(sized, key)
        if ref is None:
            image = self.renderer.render(sized).copy()
            mask = self._mask(sized)
            ref = Reference(self, sized, key, image, mask, None)
            self.save(ref)
        self._made[key] = ref
        return ref

    def _mask(self, scene) -> np.ndarray:
        """The body's coverage at one sample per pixel: the triangle buffer of the frame drawn
        at ssaa 1 (the float buffers' ``mask`` is the same buffer)."""
        r = self.renderer
        if scene["render.ssaa"] != 1:  # else the image just drawn left it in the framebuffer
            r.render(scene.updated({"render.ssaa": 1}))
        return (r.framebuffer.vis_tri >= 0).copy()

    def _path(self, key: str) -> Path | None:
        return None if self.folder is None else self.folder / f"{key}.npz"

    def _load(self, scene, key: str) -> Reference | None:
        path = self._path(key)
        if path is None or not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                image, mask = data["image"], data["mask"]
                names = [str(n) for n in data["variant_names"]] if "variant_names" in data else None
                known = {n: data[f"variant_{n}"] for n in names} if names is not None else None
        except (OSError, ValueError, KeyError):  # a damaged cache file is re-rendered, never trusted
            return None
        return Reference(self, scene, key, image, mask, known)

    def save(self, ref: Reference) -> None:
        path = self._path(ref.key)
        if path is None:
            return
        from ..files import write_atomic

        arrays = {"image": ref.image, "mask": ref.mask}
        if ref._variants is not None:
            arrays["variant_names"] = np.array(list(ref._variants), dtype="U64")
            arrays.update({f"variant_{n}": v for n, v in ref._variants.items()})
        data = io.BytesIO()
        np.savez_compressed(data, **arrays)
        write_atomic(path, data.getvalue())
