"""Reads mesh files with MeshLab (pymeshlab) and prints one JSON object per file.

Run as a process of its own (tests/test_export.py does): pymeshlab ships its own Qt 5,
OpenMP and TBB libraries, which are kept away from the test process's PySide6 (Qt 6) and
numba. Exit status 3: pymeshlab is not installed. The files are the arguments, or, with
none, one path a line on standard input until it closes (tests/test_export.py keeps one
such process for all its reads: starting pymeshlab took about 0.35 CPU-s a read); each
file is read into a MeshSet of its own either way."""
import json
import sys

try:
    import pymeshlab
except ImportError:
    sys.stderr.write("pymeshlab is not installed (it is in the test extra: pip install -e '.[test]')\n")
    raise SystemExit(3)



def read(path: str) -> dict:
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    mesh = ms.current_mesh()
    topology, geometry = ms.get_topological_measures(), ms.get_geometric_measures()
    return {
        "vertices": mesh.vertex_number(),
        "components": topology["connected_components_number"],
        "boundary_edges": topology["boundary_edges"],
        "manifold": topology["is_mesh_two_manifold"],
        "volume": geometry.get("mesh_volume"),
        "positions": mesh.vertex_matrix().tolist(),
        "polygons": [p.tolist() for p in mesh.polygonal_face_list()],
    }


if sys.argv[1:]:
    for path in sys.argv[1:]:
        print(json.dumps(read(path)), flush=True)
else:
    print("ready", flush=True)
    for line in sys.stdin:
        try:
            print(json.dumps(read(line.rstrip("\n"))), flush=True)
        except Exception as e:  # the asking test fails with it; the next file is read as ever
            print(json.dumps({"error": f"{type(e).__name__}: {e}"}), flush=True)
