"""Scenes of many luminaires against the same number of Mitsuba built-ins: load time, first
render, steady render and resident memory, each configuration in a fresh process.

    python scripts/bench_scale.py [--n 1 4 16 64 256] [--kinds point array area panels] [--layout grid|hall]
                                  [--res 256] [--spp 128] [--rounds R] [--out docs/bench_scale]

N luminaires on a grid 1 m apart, 3 m over a floor, aimed down; 256², path tracing (depth 3),
``--spp`` samples (128, as the issue measured). ``point``: N ``photometric_point`` of one file (and
of 4 files) against N built-in ``point``; ``array``: one ``photometric_array`` of N members (light
tree selection, of one file and of 4 files; and uniform selection) against N ``point``;
``--layout hall`` puts them 2.5 m apart, 2.8 m up, each yawed 17° from the last, over a floor
with boxes, all of one corpus file (a hall the other benchmarks do not use). The selections are
the grid (the default), the tree (``_tree``) and uniform (``_uniform``).
``area``: N ``photometric_area`` 0.3 m panels against N built-in ``area``
lights on the same rectangles; ``panels``: the same panels as one ``photometric_panels`` mesh per
file (light tree selection, of one file and of 4 files; and uniform selection). A built-in/built-in pair in the same run is the control for the
machine's noise. Reconstruction cache off, so "load" includes one fit per distinct file. With
``--rounds R`` every configuration of an N runs R times in turn, each in a fresh process, and the
rows are medians (fresh processes differ by up to ±15 % on a small machine). Not in one process:
Dr.Jit traces every live emitter into every render, so there the built-ins' scene would also pay
for the other scenes' Python luminaires (measured: 256 built-in area lights 3.1 s a render beside
two scenes of 256 photometric_area, against 0.95 s alone).
"""

import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import json
import os
import subprocess
import sys

import numpy as np

from _common import grid_scene, mitsuba, selection_options

HERE = os.path.dirname(os.path.abspath(__file__))
FILES = [os.path.join(HERE, "..", "scenes", "luminaires", f"{n}.ies") for n in ("troffer", "batwing", "wallwasher", "road")]
# the hall's luminaire: a real file of the corpus (the bundled troffer where the corpus is absent)
HALL_FILE = os.path.join(HERE, "..", "..", "shared", "photometry", "real", "eulumdat-rs__Indoor_60W_120G_5300LM_5000K_OVNI.ies")


CONFIGS = {"point": [("point", 1), ("point", 1), ("photometric_point", 1), ("photometric_point", 4)],
           "array": [("point", 1), ("point", 1), ("photometric_array", 1), ("photometric_array", 4),
                     ("photometric_array_tree", 1), ("photometric_array_uniform", 1), ("photometric_array_uniform", 4)],
           "area": [("area", 1), ("area", 1), ("photometric_area", 1), ("photometric_area", 4)],
           "panels": [("area", 1), ("area", 1), ("photometric_panels", 1), ("photometric_panels", 4),
                      ("photometric_panels_tree", 1), ("photometric_panels_uniform", 1)]}


def start_mitsuba():
    mi, _ = mitsuba()
    return mi


def hall_scene(mi, n, res, spp):
    """The ``hall`` layout: places on a 2.5 m grid 2.8 m up, each yawed 17° from the last, over a
    floor with a 1 m box between every other four places (the occluders), ``path`` depth 3.
    Returns (the scene dict, side, spacing, height, yaw per place)."""
    T = mi.ScalarTransform4f
    scene, side = grid_scene(mi, n, res, spp)
    size = 2.5 * side
    scene["sensor"]["to_world"] = T().look_at(origin=[size / 2, -0.6 * size, 0.5 * size + 3],
                                              target=[size / 2, size / 2, 0], up=[0, 0, 1])
    scene["floor"]["to_world"] = T().translate([size / 2 - 1.25, size / 2 - 1.25, 0]).scale(size / 2 + 2)
    for j in range(0, side - 1, 2):
        for i in range(0, side - 1, 2):
            scene[f"box{i}_{j}"] = {"type": "cube", "bsdf": {"type": "diffuse"},
                                    "to_world": T().translate([2.5 * i + 1.25, 2.5 * j + 1.25, 0.5]).scale(0.5)}
    return scene, side, 2.5, 2.8, 17.0


def build(mi, n, light, files, spp, res, layout="grid"):
    """The scene of N luminaires of a configuration, loaded."""
    from emitters.panels import panels_mesh
    T = mi.ScalarTransform4f
    if layout == "hall":
        scene, side, step, height, yaw = hall_scene(mi, n, res, spp)
    else:
        (scene, side), step, height, yaw = grid_scene(mi, n, res, spp), 1.0, 3.0, 0.0
    panels = {}
    suffix = light.rsplit("_", 1)[-1]
    options = selection_options(suffix) if suffix not in ("point", "array", "panels") else {"selection": "grid"}
    hall_file = HALL_FILE if os.path.exists(HALL_FILE) else FILES[0]
    for i in range(n):
        pose = T().translate([step * (i % side), step * (i // side), height]).rotate([0, 0, 1], yaw * i) \
            .rotate([1, 0, 0], 180)
        f = hall_file if layout == "hall" else FILES[i % files]
        if light == "point":
            scene[f"l{i}"] = {"type": "point", "to_world": pose, "intensity": 200.0}
        elif light == "photometric_point":
            scene[f"l{i}"] = {"type": "photometric_point", "filename": f, "to_world": pose}
        elif light.startswith("photometric_array"):
            scene.setdefault("lamps", {"type": "photometric_array", **options})[f"l{i}"] = \
                {"type": "photometric_point", "filename": f, "to_world": pose}
        elif light.startswith("photometric_panels"):
            panels.setdefault(f, []).append(np.array((pose @ T().scale(0.15)).matrix))
        elif light == "area":
            scene[f"l{i}"] = {"type": "rectangle", "to_world": pose @ T().scale(0.15),
                              "emitter": {"type": "area", "radiance": 500.0}}
        else:
            scene[f"l{i}"] = {"type": "rectangle", "to_world": pose @ T().scale(0.15),
                              "emitter": {"type": "photometric_area", "filename": f}}
    for k, (f, poses) in enumerate(panels.items()):
        scene[f"panels{k}"] = panels_mesh(mi, poses, {"type": "photometric_panels", "filename": f, **options})
    return mi.load_dict(scene)


def render_time(mi, scene):
    import time

    import drjit as dr
    t = time.perf_counter()
    img = mi.render(scene, seed=1)
    dr.eval(img)
    dr.sync_thread()
    return time.perf_counter() - t


def child(n, light, files, spp, res, layout="grid"):
    """Run in the fresh process: build, load, render, measure."""
    import resource
    import time
    mi = start_mitsuba()
    start = time.perf_counter()
    s = build(mi, n, light, files, spp, res, layout)
    load = time.perf_counter() - start
    first = render_time(mi, s)
    steady = sorted(render_time(mi, s) for _ in range(3))[1]
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return {"n": n, "light": light, "files": files, "layout": layout, "spp": spp, "res": res, "load_s": load,
            "first_s": first, "steady_s": steady, "rss_mb": rss}


def table(rows):
    """Markdown tables (one per kind) of render-time ratios against the built-ins of the same N."""
    lines = []
    kinds = {"point": ("point", ["photometric_point"]),
             "array": ("point", ["photometric_array", "photometric_array_tree", "photometric_array_uniform"]),
             "area": ("area", ["photometric_area"]),
             "panels": ("area", ["photometric_panels", "photometric_panels_tree", "photometric_panels_uniform"])}
    for kind, (builtin, lights) in kinds.items():
        section = [r for r in rows if r.get("kind", kind) == kind]
        ns = sorted({r["n"] for r in section if r["light"] in lights})
        if not ns:
            continue
        lines += [f"| {kind}: N | light, files | runs | load (s) | first render ÷ built-in | steady ÷ built-in | "
                  "resident MB (built-in) |", "|---|---|---|---|---|---|---|"]

        def line(r, b, label):
            return (f"| {r['n']} | {label} | {r.get('rounds', 1)} | {r['load_s']:.2f} | {r['first_s'] / b['first_s']:.2f}× | "
                    f"{r['steady_s'] / b['steady_s']:.2f}× | {r['rss_mb']:.0f} ({b['rss_mb']:.0f}) |")
        for n in ns:
            base = [r for r in section if r["n"] == n and r["light"] == builtin]
            if not base:
                continue
            b = base[0]
            if len(base) > 1:
                lines.append(line(base[1], b, f"{builtin} (control), 1"))
            for r in section:
                if r["n"] == n and r["light"] in lights:
                    lines.append(line(r, b, f"{r['light']}, {r['files']}"))
        lines.append("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, nargs="+", default=[1, 4, 16, 64, 256])
    ap.add_argument("--kinds", nargs="+", default=["point", "area"])
    ap.add_argument("--spp", type=int, default=128)
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--out", default="out/bench_scale")
    ap.add_argument("--rounds", type=int, default=1,
                    help="run every configuration of an N this many times in turn (fresh processes); medians")
    ap.add_argument("--layout", choices=["grid", "hall"], default="grid",
                    help="grid: 1 m apart, 3 m up, aimed down; hall: 2.5 m apart, 2.8 m up, yawed 17° in turn, "
                         "boxes on the floor, one corpus file")
    ap.add_argument("--child", nargs=6, help=argparse.SUPPRESS)
    ap.add_argument("--table", metavar="JSON", nargs="+", help="print the tables of earlier runs and exit")
    args = ap.parse_args()
    if args.table:
        rows = []
        for path in args.table:
            with open(path) as f:
                rows += json.load(f)
        print(table(rows))
        return
    if args.child:
        n, light, files, spp, res, layout = args.child
        print(json.dumps(child(int(n), light, int(files), int(spp), int(res), layout)))
        return
    env = dict(os.environ, PHOTOMETRY_CACHE="0")
    rows = []
    for kind in args.kinds:
        configs = [c for c in CONFIGS[kind] if args.layout == "grid" or c[1] == 1]     # the hall: one file
        for n in args.n:
            runs = [[] for _ in configs]
            for _ in range(args.rounds):
                for (light, files), done in zip(configs, runs):
                    run = subprocess.run([sys.executable, __file__, "--child", str(n), light, str(files),
                                          str(args.spp), str(args.res), args.layout], capture_output=True, text=True, env=env,
                                         timeout=1800)
                    if run.returncode != 0:
                        raise SystemExit(run.stderr[-2000:])
                    done.append(json.loads(run.stdout.strip().splitlines()[-1]))
                    r = done[-1]
                    print(f"{kind:5s} N={n:4d} {light:18s} files={files}: load {r['load_s']:6.2f} s, first "
                          f"{r['first_s']:6.2f} s, steady {r['steady_s']:6.3f} s, {r['rss_mb']:7.1f} MB", flush=True)
            for done in runs:
                row = dict(done[0], kind=kind, rounds=args.rounds)
                for key in ("load_s", "first_s", "steady_s", "rss_mb"):
                    row[key] = float(np.median([r[key] for r in done]))
                    if args.rounds > 1:
                        row[key.replace("_s", "") + "_all"] = [r[key] for r in done]
                rows.append(row)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)) or ".", exist_ok=True)
    with open(args.out + ".json", "w") as f:
        json.dump(rows, f, indent=1)
    print(f"wrote {args.out}.json")
    print(table(rows))


if __name__ == "__main__":
    main()
