"""Integrators compared on the same camera rays: a deterministic estimate traced once per ray, a
Monte Carlo one ``repeats`` times, so the pixel positions' coverage of small bright features
(1–2 % of a 24 × 24 image's mean between pixel sample sets) cancels from the comparison."""

import drjit as dr
import mitsuba as mi
import numpy as np

LUMA = np.array([0.2126, 0.7152, 0.0722])


def camera_rays(scene, res=24, per_pixel=16, seed=0):
    """``per_pixel`` rays through jittered positions in each of res × res pixels of the scene's
    sensor, pixel by pixel (one wavelength sample and time for all)."""
    rng = np.random.default_rng(seed)
    pixel = np.repeat(np.arange(res * res), per_pixel)
    x = (pixel % res + rng.random(len(pixel))) / res
    y = (pixel // res + rng.random(len(pixel))) / res
    ray, _ = scene.sensors()[0].sample_ray(0.0, 0.5, mi.Point2f(x.astype(np.float32), y.astype(np.float32)),
                                           mi.Point2f(0.5, 0.5))
    return ray


def trace(scene, integrator, ray, repeats=1, seed=0):
    """Luminance an integrator (a dict) estimates along each ray, traced ``repeats`` times with
    independent samples: an array (repeats, rays)."""
    n = dr.width(ray)
    rays = dr.gather(mi.Ray3f, ray, dr.arange(mi.UInt32, n * repeats) % n) if repeats > 1 else ray
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, n * repeats)
    value, _, _ = mi.load_dict(integrator).sample(scene, sampler, rays, None, True)
    return (LUMA @ np.array(value, dtype=np.float64)).reshape(repeats, n)


class Estimate:
    """Per-ray means of an integrator on fixed rays: one trace for a deterministic one, batches
    of ``batch`` independent traces for a Monte Carlo one, added on demand (``more``)."""

    def __init__(self, scene, integrator, ray, deterministic=False, batch=8, seed=0):
        self.scene, self.integrator, self.ray, self.batch = scene, integrator, ray, batch
        self.deterministic, self.seed, self.batches = deterministic, seed, []
        self.more()

    def more(self):
        if self.deterministic and self.batches:
            return
        r = 1 if self.deterministic else self.batch
        self.batches.append(trace(self.scene, self.integrator, self.ray, r, self.seed + len(self.batches)).mean(0))

    @property
    def repeats(self):
        return len(self.batches) * (1 if self.deterministic else self.batch)

    @property
    def per_ray(self):
        return np.mean(self.batches, axis=0)

    @property
    def variance(self):
        """Variance of the image mean from the spread of the batches' means (none known from one)."""
        if self.deterministic:
            return 0.0
        if len(self.batches) < 2:
            return np.inf
        return np.var([b.mean() for b in self.batches], ddof=1) / len(self.batches)


def difference(a, b, rel_se=0.01, cap=64):
    """The relative difference of two estimates' image means and its standard error (from the
    per-ray differences); the noisier Monte Carlo estimate is traced further until that error is
    below ``rel_se`` or each has ``cap`` repeats."""
    while True:
        d = a.per_ray - b.per_ray
        scale = b.per_ray.mean()
        se = d.std(ddof=1) / np.sqrt(len(d)) / scale
        noisy = [e for e in (a, b) if not e.deterministic and e.repeats < cap]
        if se <= rel_se or not noisy:
            return d.mean() / scale, se
        max(noisy, key=lambda e: e.variance).more()
