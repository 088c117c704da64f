"""The table of tests/cpu_profile.py's files: per file and per test, CPU seconds first.

    python tests/cpu_profile_report.py FOLDER [TOP]
"""
import json, sys, glob, collections, os
d = sys.argv[1]; top = int(sys.argv[2]) if len(sys.argv) > 2 else 40
rows = []
for f in sorted(glob.glob(os.path.join(d, "gw*.jsonl")) + glob.glob(os.path.join(d, "main.jsonl"))):
    if f.endswith(".compiles.jsonl"):
        continue
    w = os.path.basename(f)[:-6]
    for line in open(f):
        r = json.loads(line); r["w"] = w; rows.append(r)
tests = [r for r in rows if not r["id"].startswith("<")]
per_file = collections.defaultdict(lambda: [0, 0.0, 0.0, 0.0, ""])
for r in tests:
    p = per_file[r["id"].split("::")[0]]
    p[0] += 1; p[1] += r["wall"]; p[2] += r["self"]; p[3] += r["child"]; p[4] = r["w"]
tot = sum(r["self"] + r["child"] for r in tests)
print(f"{len(tests)} tests; CPU sum self+child {tot:.0f} s; wall sum {sum(r['wall'] for r in tests):.0f}")
for r in rows:
    if r["id"] in ("<collect>", "<end>"):
        print(r["w"], r["id"], f"wall {r['wall']:.1f} self {r['self']:.1f} child {r['child']:.1f}")
ends = {r["w"]: r["t"] for r in rows if r["id"] == "<end>"}
print("end times:", {w: round(t - min(ends.values()), 1) for w, t in ends.items()})
print("\nper file (n, wall, selfcpu, childcpu, cpu, worker):")
for f, p in sorted(per_file.items(), key=lambda kv: -(kv[1][2] + kv[1][3]))[:top]:
    print(f"{f:45s} {p[0]:4d} {p[1]:7.1f} {p[2]:7.1f} {p[3]:7.1f} {p[2]+p[3]:7.1f} {p[4]}")
print("\nper test:")
for r in sorted(tests, key=lambda r: -(r["self"] + r["child"]))[:top]:
    print(f"{r['self']+r['child']:7.1f} cpu {r['wall']:7.1f} wall  {r['id'][:110]} {r['w']}")

# numba compiles: seconds per process, and the (kernel, signature) pairs compiled in more than one
compiles = []
for f in glob.glob(os.path.join(d, "*.compiles.jsonl")):
    w = os.path.basename(f).split(".")[0]
    compiles += [dict(json.loads(line), w=w) for line in open(f)]
if compiles:
    real = [c for c in compiles if "unicode_type" not in c["sig"]]  # a literal key's aborted first try
    by_w = collections.Counter()
    for c in real:
        by_w[c["w"]] += c["s"]
    print("\ncompile seconds (wall) per process:", {w: round(s, 1) for w, s in by_w.items()})
    seen = collections.defaultdict(list)
    for c in real:
        seen[(c["m"], c["k"], c["sig"])].append(c)
    twice = {k: v for k, v in seen.items() if len({c["w"] for c in v}) > 1}
    print(f"compiled in more than one process: {len(twice)} kernels, "
          f"{sum(sum(c['s'] for c in v) - max(c['s'] for c in v) for v in twice.values()):.1f} s beyond the first")
    for (m, k, sig), v in sorted(twice.items(), key=lambda kv: -sum(c["s"] for c in kv[1]))[:top]:
        print(f"  {m}.{k} {sig[:70]} " + ", ".join(f"{c['w']} {c['s']:.1f} s" for c in v))
