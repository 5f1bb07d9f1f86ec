"""The frame of photometric_cylinder: a diagram of the tube (Mitsuba's cylinder, local z axis
from p0 to p1) with the luminaire's axes drawn on it.

    python scripts/cylinder_frame_figure.py [--out docs/cylinder_frame.png]
"""

import argparse
import os

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="docs/cylinder_frame.png")
    args = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(6.4, 5))
    ax = fig.add_subplot(projection="3d")
    phi, z = np.meshgrid(np.linspace(0, 2 * np.pi, 48), np.linspace(0, 1, 2))
    ax.plot_surface(0.15 * np.cos(phi), 0.15 * np.sin(phi), z, color="#cfd8e3", alpha=0.45, linewidth=0)
    arrows = [((0, 0, 0), (0, 0, 1.35), "k", "cylinder local z = axis p0→p1\n= luminaire C = 0° (local +X)"),
              ((0, 0, 0.5), (0.75, 0, 0), "tab:red", "cylinder local x\n= nadir, γ = 0 (luminaire +Z)"),
              ((0, 0, 0.5), (0, 0.75, 0), "tab:blue", "cylinder local y\n= C = 90° (luminaire −Y)")]
    for (x, y, zz), (u, v, w), color, label in arrows:
        ax.quiver(x, y, zz, u, v, w, color=color, arrow_length_ratio=0.12, linewidth=2)
        ax.text(x + u * 1.05, y + v * 1.05, zz + w * 1.05, label, color=color, fontsize=8)
    ax.text(0.02, 0, -0.08, "p0", fontsize=8)
    ax.text(0.02, 0, 1.04, "p1", fontsize=8)
    ax.set_xlim(-0.6, 0.9), ax.set_ylim(-0.6, 0.9), ax.set_zlim(0, 1.4)
    ax.set_box_aspect((1.5, 1.5, 1.4))
    ax.set_axis_off()
    ax.view_init(elev=18, azim=-60)
    ax.set_title("photometric_cylinder frame: rotate the cylinder about its axis to aim the nadir", fontsize=9)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
