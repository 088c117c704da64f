"""The module map's rules, read from the sources (docs/architecture.md): no import circle
among the pipeline's modules, the pipeline never decodes a shader, and no dotted scene key
is read below the Frame and body builders."""
import ast
import re
from pathlib import Path

import shadelab

SRC = Path(shadelab.__file__).parent


def _imports(path: Path, package: str) -> set[str]:
    """Every shadelab module ``path`` imports, at module level or inside functions."""
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package.split(".")[: len(package.split(".")) - node.level + 1]
            stem = ".".join(base + ([node.module] if node.module else []))
            found.add(stem)
            found.update(f"{stem}.{a.name}" for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("shadelab"):
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("shadelab"))
    return found


def _pipeline_graph() -> dict[str, set[str]]:
    modules = {f"shadelab.pipeline.{p.stem}": p for p in (SRC / "pipeline").glob("*.py") if p.stem != "__init__"}
    return {name: {m for m in _imports(path, "shadelab.pipeline") if m in modules and m != name}
            for name, path in modules.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(node):
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        state[node] = 2
        path.pop()
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_circle_among_the_pipeline_modules():
    graph = _pipeline_graph()
    assert "shadelab.pipeline.draw" in graph["shadelab.pipeline.renderer"]  # the graph is not vacuous
    assert _cycle(graph) is None


def test_the_pipeline_never_decodes_a_shader():
    """pipeline/ reaches shading/ only through the shader contract (shader.py), the
    kernel-calling helpers and the material's type, never the models' parameter block."""
    for path in (SRC / "pipeline").glob("*.py"):
        imported = _imports(path, "shadelab.pipeline")
        assert not any(m.startswith("shadelab.shading.models") for m in imported), path.name
        assert not any(m.startswith(("shadelab.shading.entry_points", "shadelab.shading.term_kernel"))
                       for m in imported), path.name
        assert not re.search(r"params\[(EYE|LIGHT)", path.read_text()), path.name


def test_no_dotted_scene_key_is_read_below_the_builders():
    """The Frame (pipeline/frame.py) and the body (solid.py) are built from the scene;
    everything below them reads typed values."""
    builders = {SRC / "scene.py", SRC / "pipeline" / "frame.py", SRC / "solid.py"}
    below = [p for d in ("pipeline", "shading", "geometry", "analysis", "linalg") for p in (SRC / d).glob("*.py")]
    below += [SRC / "probe.py", SRC / "viewer" / "probe_worker.py"]
    offenders = [f"{p.relative_to(SRC)}:{i}" for p in below if p not in builders
                 for i, line in enumerate(p.read_text().splitlines(), 1) if re.search(r"scene\[\s*[\"']", line)]
    assert offenders == []
