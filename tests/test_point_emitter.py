"""photometric_point in Mitsuba: analytic floor radiance, frame convention, agreement with
Mitsuba's point light, ptracer vs path, RGB vs spectral, no NaN in hard places."""

import math
import os
from pathlib import Path

import numpy as np
import pytest

import emitters
import mitsuba as mi
from conftest import SCENES, needs_real, real_path

RHO = 0.5
LUMA = np.array([0.2126, 0.7152, 0.0722])


pytestmark = pytest.mark.usefixtures("rgb")


def floor_scene(light, integrator=None, res=48, half=3.0, camera_height=6.0):
    return mi.load_dict({
        "type": "scene",
        "integrator": integrator or {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0},
        "sensor": {"type": "perspective", "fov": 2 * math.degrees(math.atan(half / camera_height)),
                   "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, camera_height], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent"}},
        "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(2 * half),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [RHO] * 3}}},
        "light": light})


def render(scene, spp=16, seed=0):
    return np.array(mi.render(scene, spp=spp, seed=seed))


def positions(scene, spp=16, seed=0):
    aov = mi.load_dict({"type": "aov", "aovs": "p:position"})
    return np.array(mi.render(scene, integrator=aov, spp=spp, seed=seed))[..., :3]


def analytic_floor(solid, to_world, p):
    """ρ/π · I(ω) cos α / d² at floor points p (normal +Z), I from the same reconstruction."""
    m = np.array(to_world.matrix, dtype=np.float64)
    light = m[:3, 3]
    v = light[None, :] - p.reshape(-1, 3)
    d = np.linalg.norm(v, axis=1)
    w = -v / d[:, None]
    local = w @ np.linalg.inv(m[:3, :3]).T
    local /= np.linalg.norm(local, axis=1, keepdims=True)
    cos_a = np.maximum(v[:, 2] / d, 0.0)
    return (RHO / math.pi * solid.evaluate(local) * cos_a / d ** 2).reshape(p.shape[:-1])


def light_dict(filename, to_world, **extra):
    return dict({"type": "photometric_point", "filename": filename, "to_world": to_world}, **extra)


TRANSFORMS = {
    "down": mi.ScalarTransform4f().look_at(origin=[0.3, -0.2, 2.0], target=[0.3, -0.2, 0.0], up=[0, 1, 0]),
    "tilted": mi.ScalarTransform4f().look_at(origin=[-0.5, 0.4, 1.8], target=[1.0, 0.6, 0.0], up=[0, 0, 1]),
    "rotated": mi.ScalarTransform4f().translate([0, 0, 2.2]) @ mi.ScalarTransform4f().rotate([0, 0, 1], 37)
    @ mi.ScalarTransform4f().rotate([1, 0, 0], 180),
}


@needs_real
@pytest.mark.parametrize("name", ["cu-calc__3.IES", "luxcore__ASA_15M_R2.ies", "eulumdat-luminance__sample_05.ldt"])
@pytest.mark.parametrize("pose", sorted(TRANSFORMS))
def test_floor_radiance_matches_analytic(name, pose):
    to_world = TRANSFORMS[pose]
    scene = floor_scene(light_dict(real_path(name), to_world))
    img = render(scene)[..., :3] @ LUMA
    p = positions(scene)
    solid = scene.emitters()[0].solid
    ref = analytic_floor(solid, to_world, p)
    lit = ref > 0.01 * ref.max()
    assert lit.sum() > 200
    assert np.mean(np.abs(img[lit] - ref[lit]) / ref[lit]) <= 0.01


def _asymmetric_file(tmp_path, peak_c):
    """A full 0-360 file whose only beam points at C = peak_c, γ = 50°."""
    from photometry.ies import format_ies
    gamma = np.arange(0.0, 181.0, 5.0)
    c = np.arange(0.0, 361.0, 10.0)
    dc = np.radians((c[:, None] - peak_c + 180.0) % 360.0 - 180.0)
    cd = 1000.0 * np.exp(-(dc / 0.3) ** 2) * np.exp(-((np.radians(gamma)[None, :] - np.radians(50.0)) / 0.15) ** 2)
    path = tmp_path / f"beam_{int(peak_c)}.ies"
    path.write_text(format_ies(gamma, c, cd + 1.0))
    return str(path)


@pytest.mark.parametrize("peak_c,expected", [(0.0, (-1.0, 0.0)), (90.0, (0.0, -1.0)), (180.0, (1.0, 0.0)),
                                             (270.0, (0.0, 1.0))])
def test_brightest_c_plane_lands_where_the_convention_says(tmp_path, peak_c, expected):
    # look_at down the -Z axis with up = +Y: local +X is world -X and local -Y is world -Y, so
    # C = 0° lands at world -X and C = 90° (counterclockwise seen from above) at world -Y.
    h = 1.5
    to_world = mi.ScalarTransform4f().look_at(origin=[0, 0, h], target=[0, 0, 0], up=[0, 1, 0])
    np.testing.assert_allclose(np.array(to_world.matrix)[:3, 0], [-1, 0, 0], atol=1e-6)
    scene = floor_scene(light_dict(_asymmetric_file(tmp_path, peak_c), to_world))
    img = render(scene, spp=4)[..., :3] @ LUMA
    p = positions(scene, spp=4)
    j = np.unravel_index(np.argmax(img), img.shape)
    spot = p[j][:2] / np.linalg.norm(p[j][:2])
    np.testing.assert_allclose(spot, expected, atol=0.15)
    # On the floor E ∝ I(γ) cos³γ: the brightest ring lies inside the beam's γ = 50°.
    gamma = np.radians(np.linspace(30, 60, 3001))
    e = np.exp(-((gamma - np.radians(50.0)) / 0.15) ** 2) * np.cos(gamma) ** 3
    radius = h * math.tan(gamma[np.argmax(e)])
    assert np.linalg.norm(p[j][:2]) == pytest.approx(radius, abs=2 * 6.0 / 48)


def test_isotropic_equals_mitsuba_point():
    a = render(floor_scene({"type": "point", "position": [0.2, 0.1, 1.5], "intensity": {"type": "rgb", "value": [3, 2, 1]}}), seed=3)
    b = render(floor_scene({"type": "photometric_point", "intensity": {"type": "rgb", "value": [3, 2, 1]},
                            "to_world": mi.ScalarTransform4f().translate([0.2, 0.1, 1.5])}), seed=3)
    np.testing.assert_allclose(b, a, rtol=1e-5, atol=1e-7)


def test_scale_multiplies_and_updates_without_new_values_breaking():
    scene = floor_scene({"type": "photometric_point", "to_world": mi.ScalarTransform4f().translate([0, 0, 1.5])})
    base = render(scene, seed=1)
    params = mi.traverse(scene)
    params["light.scale"] = 2.5
    params.update()
    np.testing.assert_allclose(render(scene, seed=1), 2.5 * base, rtol=1e-5, atol=1e-8)


def test_ptracer_agrees_with_path():
    f = os.path.join(SCENES, "luminaires", "wallwasher.ies")
    to_world = mi.ScalarTransform4f().look_at(origin=[0, 0, 1.2], target=[0, 0, 0], up=[0, 1, 0])
    path = render(floor_scene(light_dict(f, to_world), {"type": "path", "max_depth": 2}, res=24), spp=256)
    ptr = render(floor_scene(light_dict(f, to_world), {"type": "ptracer", "max_depth": 2}, res=24), spp=256)
    assert ptr.mean() == pytest.approx(path.mean(), rel=0.02)
    # 4x4 blocks agree within noise.
    a = path[..., :3].reshape(6, 4, 6, 4, 3).mean(axis=(1, 3, 4))
    b = ptr[..., :3].reshape(6, 4, 6, 4, 3).mean(axis=(1, 3, 4))
    bright = a > 0.1 * a.max()
    assert np.median(np.abs(b[bright] / a[bright] - 1)) < 0.05


def test_rgb_and_spectral_agree_in_luminance():
    f = os.path.join(SCENES, "luminaires", "batwing.ies")
    to_world = mi.ScalarTransform4f().look_at(origin=[0, 0, 1.5], target=[0, 0, 0], up=[0, 1, 0])
    rgb = render(floor_scene(light_dict(f, to_world)), spp=8)[..., :3] @ LUMA
    mi.set_variant("llvm_ad_spectral")
    emitters.register()
    spec = render(floor_scene(light_dict(f, to_world)), spp=8)[..., :3] @ LUMA
    mi.set_variant("llvm_ad_rgb")
    assert spec.mean() == pytest.approx(rgb.mean(), rel=0.01)


def test_no_nan_at_the_light_grazing_and_in_the_dark_zone():
    f = os.path.join(SCENES, "luminaires", "spot.ies")
    # The light sits on the floor (receivers at distance 0 and at grazing angles), aimed
    # along the floor so half the floor is in its zero-intensity zone (γ > 90°).
    to_world = mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=[1, 0, 0], up=[0, 0, 1])
    for integrator in ({"type": "direct"}, {"type": "path"}, {"type": "ptracer"}):
        img = render(floor_scene(light_dict(f, to_world), integrator, res=33), spp=4)
        assert np.all(np.isfinite(img))
        assert np.all(img >= 0)
    img = render(floor_scene(light_dict(f, to_world), res=33), spp=4)[..., :3] @ LUMA
    assert img[:, :16].max() == 0.0 or img[:, 17:].max() == 0.0   # the side behind the spot stays dark


def test_register_is_idempotent_and_per_variant():
    a = emitters.register()
    assert emitters.register() is a
    mi.set_variant("llvm_ad_spectral")
    b = emitters.register()
    assert b is not a and b["photometric_point"] is not a["photometric_point"]
    mi.set_variant("llvm_ad_rgb")
    assert emitters.register() is a


def test_cli_render_writes_exr_and_png(tmp_path):
    import subprocess
    import sys
    out = tmp_path / "r.exr"
    r = subprocess.run([sys.executable, "-m", "emitters.tools.cli", "render", os.path.join(SCENES, "point_photometric.xml"),
                        "-o", str(out), "--spp", "2", "-D", "res=32"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    img = np.array(mi.Bitmap(str(out)))
    assert img.shape[:2] == (32, 32) and np.all(np.isfinite(img)) and img.max() > 0
    assert (tmp_path / "r.png").exists()
    bad = tmp_path / "bad.xml"
    bad.write_text(Path(SCENES, "point_photometric.xml").read_text().replace("wallwasher.ies", "missing.ies"))
    r = subprocess.run([sys.executable, "-m", "emitters.tools.cli", "render", str(bad)], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "luminaire file not found" in r.stderr


def test_emitters_are_freed_with_their_scene():
    import gc
    import weakref
    refs = []
    for _ in range(3):
        scene = floor_scene(light_dict(os.path.join(SCENES, "luminaires", "spot.ies"),
                                       mi.ScalarTransform4f().translate([0, 0, 1])), res=8)
        render(scene, spp=1)
        refs.append(weakref.ref(scene.emitters()[0]))
        del scene
    gc.collect()
    assert [r() is None for r in refs] == [True, True, True]


@pytest.mark.parametrize("variant", ["llvm_ad_rgb", "llvm_ad_spectral"])
@pytest.mark.parametrize("name", ["wallwasher.ies", "spot.ies", "isotropic"])
def test_short_light_sample_is_the_general_one_and_the_float64_value(variant, name):
    """sample_direction's short form (what Mitsuba's integrators trace for a point without near
    field or pose gradients) gives walk_eval's value (the general form) to float32 rounding, the
    float64 I(ω)/d² with the geometry of a float64 computation, and nothing at the light itself."""
    mi.set_variant(variant)
    emitters.register()
    import drjit as dr
    T = mi.ScalarTransform4f
    to_world = T().translate([0.3, -0.2, 2.0]) @ T().rotate([0, 0, 1], 37) @ T().rotate([0.6, 0.8, 0], 160)
    light = {"type": "photometric_point", "to_world": to_world, "scale": 1.7}
    if name != "isotropic":
        light["filename"] = os.path.join(SCENES, "luminaires", name)
    em = mi.load_dict(light)
    tinted = mi.load_dict(dict(light, intensity={"type": "rgb", "value": [0.9, 0.6, 0.3]}))
    assert em._short_form() and tinted._short_form()
    rng = np.random.default_rng(5)
    gamma, c, r = rng.uniform(0, 2.0, 4000), rng.uniform(0, 2 * np.pi, 4000), rng.uniform(0.2, 6.0, 4000)
    toward = np.stack([np.sin(gamma) * np.cos(c), np.sin(gamma) * np.sin(c), np.cos(gamma)], 1)   # γ up to 115°
    m = np.array(to_world.matrix, dtype=np.float64)
    p = np.concatenate([[m[:3, 3]], m[:3, 3] + r[:, None] * toward @ m[:3, :3].T])
    it = dr.zeros(mi.SurfaceInteraction3f, len(p))
    it.p = mi.Point3f(*[mi.Float(col.astype(np.float32)) for col in p.T])
    it.n = mi.Normal3f(0, 0, 1)
    if mi.is_spectral:
        it.wavelengths = mi.sample_rgb_spectrum(mi.Float(np.linspace(0.01, 0.99, len(p)).astype(np.float32)))[0]
    for e in (em, tinted):
        ds, w = e.sample_direction(it, mi.Point2f(0.5, 0.5), True)
        general = np.array(e.walk_eval(it, ds))
        np.testing.assert_allclose(np.array(w), general, rtol=2e-5, atol=2e-6 * general.max())
    ds, w = em.sample_direction(it, mi.Point2f(0.5, 0.5), True)
    w = np.array(w).T
    v = m[:3, 3][None, :] - p.astype(np.float32).astype(np.float64)
    dist = np.linalg.norm(v, axis=1)
    assert np.all(w[0] == 0.0) and np.all(np.isfinite(np.array(ds.d)))
    d, dist, w = v[1:] / dist[1:, None], dist[1:], w[1:]
    np.testing.assert_allclose(np.array(ds.d).T[1:], d, atol=2e-6)
    np.testing.assert_allclose(np.array(ds.dist)[1:], dist, rtol=2e-6)
    local = -d @ m[:3, :3]
    local /= np.linalg.norm(local, axis=1, keepdims=True)
    candela = 1.0 if name == "isotropic" else em.solid.evaluate(local)
    expected = 1.7 * candela / dist ** 2
    lum = w.mean(axis=1) if mi.is_spectral else w @ LUMA
    lit = np.asarray(candela) * np.ones(len(dist)) > 1e-3 * np.max(candela)
    assert lit.sum() > 200 and np.all(lum[~lit] <= 2e-3 * np.max(candela) * 1.7 / dist[~lit] ** 2)
    if not mi.is_spectral:
        np.testing.assert_allclose(lum[lit], expected[lit], rtol=1e-4)
    mi.set_variant("llvm_ad_rgb")
