"""Plots a user of photometric data expects: polar candela curves (as datasheets show them)."""

import numpy as np


def polar_curves(model, step_deg=1.0):
    """Intensity along the C0-C180 and C90-C270 planes, as a signed angle −180..180°
    (negative: the C180 / C270 half), from the model's bilinear grid (Type C angles)."""
    gamma = np.arange(0.0, 180.0 + 1e-9, step_deg)
    signed = np.concatenate([-gamma[::-1], gamma[1:]])
    d_c0 = _type_c_dirs(0.0, gamma)
    d_c90 = _type_c_dirs(90.0, gamma)
    d_c180 = _type_c_dirs(180.0, gamma)
    d_c270 = _type_c_dirs(270.0, gamma)
    c0_c180 = np.concatenate([model.evaluate(d_c180)[::-1], model.evaluate(d_c0)[1:]])
    c90_c270 = np.concatenate([model.evaluate(d_c270)[::-1], model.evaluate(d_c90)[1:]])
    return signed, c0_c180, c90_c270


def _type_c_dirs(c_deg, gamma_deg):
    c, g = np.radians(c_deg), np.radians(gamma_deg)
    return np.stack([np.sin(g) * np.cos(c), -np.sin(g) * np.sin(c) + 0.0 * g, np.cos(g)], -1)


def polar_plot(model, out, title=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    angle, a, b = polar_curves(model)
    fig = plt.figure(figsize=(5.2, 5.4))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("S")          # nadir down, as on datasheets
    ax.plot(np.radians(angle), a, label="C0 – C180")
    ax.plot(np.radians(angle), b, "--", label="C90 – C270")
    ax.set_thetagrids(range(0, 360, 30), labels=[f"{(t if t <= 180 else 360 - t)}°" for t in range(0, 360, 30)])
    ax.legend(loc="lower right", fontsize=8, bbox_to_anchor=(1.12, -0.08))
    ax.set_title(title or "candela", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    return angle, a, b
