"""The machine code of the row and term kernels, as fingerprints to compare two checkouts.

    NUMBA_CACHE_DIR=$(mktemp -d) PYTHONPATH=SRC .venv/bin/python benchmarks/kernel_asm.py [KIND:KEY ...]

For each entry point (KIND lit or terms, KEY a shading.models.KERNEL_KEYS key; by default
lambert, phong, blinn_phong and two Cook-Torrance keys' lit kernels, phong's and one
Cook-Torrance key's term kernel) it prints, for every function of 30 or more instructions
in the entry point's compiled library, its instruction count, how many use ymm registers
and a hash of the instructions with symbol names and labels left out. Run it with each
checkout's src on PYTHONPATH and diff the outputs: equal lines are the same machine code,
instruction for instruction (docs/jit.md, "Compiling less inside the first frame's kernels")."""
from __future__ import annotations

import hashlib
import re
import sys

DEFAULT = ("lit:lambert", "lit:phong", "lit:blinn_phong", "lit:cook_torrance/beckmann/v_cavity/schlick/text",
           "lit:cook_torrance/ggx/smith/schlick_vh/physical", "terms:phong",
           "terms:cook_torrance/beckmann/v_cavity/schlick/text")


def _instructions(function_asm: str) -> list[str]:
    kept = []
    for line in function_asm.splitlines():
        line = line.split("#")[0].strip()
        if not line or line.startswith(".") or line.endswith(":"):
            continue
        kept.append(re.sub(r"\.LBB\S+|\.LCPI\S+|_ZN\S+|\.Ltmp\S+", "SYM", line))
    return kept


def main() -> None:
    from shadelab.jit.entry_points import made_entries
    from shadelab.shading import entry_points

    for spec in sys.argv[1:] or DEFAULT:
        kind, key = spec.split(":", 1)
        (entry_points.lit_entry if kind == "lit" else entry_points.terms_entry)(key)
        library = made_entries()[kind, key]._library
        for function in re.split(r"\n\s*\.type\s+", library.get_asm_str()):
            name = function.split(",", 1)[0]
            if name.startswith(("cfunc", "cpython", "_ZN08NumbaEnv")):
                continue
            instructions = _instructions(function)
            if len(instructions) < 30:
                continue
            short = re.sub(r"B\d+v\d+B.*", "", name)[-50:]
            digest = hashlib.sha256("\n".join(instructions).encode()).hexdigest()[:16]
            ymm = sum("ymm" in i for i in instructions)
            print(f"{spec} {short}: {len(instructions)} instructions, {ymm} on ymm, {digest}")


if __name__ == "__main__":
    main()
