"""The plugins as Mitsuba's own: edited through mi.traverse (a moved and re-aimed luminaire
renders as the same scene loaded fresh, with no new kernel compiled for a new pose or scale),
and a coloured intensity that keeps the file's candela."""

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import emitters
from conftest import SCENES, T, real_files, real_path
from _checks import edit_and_render

WALL = f"{SCENES}/luminaires/wallwasher.ies"

pytestmark = pytest.mark.usefixtures("rgb")


def point_scene(to_world, scale=1.0, **lamp):
    return mi.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 2},
        "sensor": {"type": "perspective", "to_world": T().look_at(origin=[0, -3, 3], target=[0, 0, 0], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 24, "height": 24},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "floor": {"type": "rectangle", "to_world": T().scale(3), "bsdf": {"type": "diffuse"}},
        "lamp": dict({"type": "photometric_point", "filename": WALL, "scale": scale, "to_world": to_world}, **lamp)})


def test_traverse_exposes_what_mitsuba_plugins_do():
    keys = set(mi.traverse(point_scene(T())).keys())
    assert {"lamp.sampling_weight", "lamp.scale", "lamp.to_world", "lamp.intensity.value"} <= keys


def test_moving_and_aiming_a_point_luminaire_equals_a_fresh_load_without_recompiling():
    scene = point_scene(T().translate([0, 0, 2]).rotate([1, 0, 0], 180))
    params = mi.traverse(scene)
    mi.render(scene, seed=1)
    target = T().translate([0.4, 0.2, 2.2]).rotate([1, 0, 0], 160).rotate([0, 0, 1], 30)
    edited = edit_and_render(scene, params, {"lamp.to_world": target, "lamp.scale": 1.7})
    fresh = np.array(mi.render(point_scene(target, 1.7), seed=1))
    assert np.abs(edited - fresh).max() <= 1e-5 * fresh.max()
    assert edited.mean() > 0


@pytest.mark.parametrize("variant", ["llvm_ad_rgb", "llvm_ad_spectral"])
def test_a_warm_intensity_keeps_the_candela(variant):
    """(1, 0.8, 0.6) renders the luminance white does (0.5 %); raw_intensity multiplies."""
    mi.set_variant(variant)
    emitters.register()
    from emitters.tools.falsecolor import luminance
    pose = T().translate([0, 0, 2]).rotate([1, 0, 0], 180)
    warm = {"type": "rgb", "value": [1.0, 0.8, 0.6]}
    white = luminance(np.array(mi.render(point_scene(pose), seed=2, spp=64))).mean()
    tinted = luminance(np.array(mi.render(point_scene(pose, intensity=warm), seed=2, spp=64))).mean()
    raw = luminance(np.array(mi.render(point_scene(pose, intensity=warm, raw_intensity=True), seed=2, spp=64))).mean()
    assert tinted == pytest.approx(white, rel=0.005)
    y = 0.2126 * 1.0 + 0.7152 * 0.8 + 0.0722 * 0.6
    assert raw == pytest.approx(white * y, rel=0.02)


def rect(emitter):
    return {"type": "rectangle", "to_world": T().translate([0, 0, 1]).rotate([1, 0, 0], 180), "emitter": emitter}


CONSTRUCTION_ERRORS = {
    "textured intensity": (lambda: rect({"type": "photometric_area", "filename": WALL,
                                         "intensity": {"type": "checkerboard"}}),
                           "photometric_area: parameter 'intensity' must be a constant"),
    "nested to_world": (lambda: rect({"type": "photometric_area", "radiance": 1.0,
                                      "to_world": T().translate([1, 0, 0])}),
                        "photometric_area: parameter 'to_world' is not allowed"),
    "bad split": (lambda: rect({"type": "photometric_area", "radiance": 1.0, "split": "golden"}),
                  "photometric_area: parameter 'split' must be one of"),
    "bad reconstruction mode": (lambda: {"type": "photometric_point", "filename": WALL, "mode": "fast"},
                                "photometric_point: parameter 'mode' must be one of 'baked', 'kernel'"),
    "bad tube sampling": (lambda: {"type": "cylinder", "emitter": {"type": "photometric_cylinder", "sampling": "round"}},
                          "photometric_cylinder: parameter 'sampling' must be one of 'exact', 'planar'"),
    "textured point intensity": (lambda: {"type": "photometric_point", "intensity": {"type": "checkerboard"}},
                                 "photometric_point: parameter 'intensity' must be a constant"),
}


@pytest.mark.parametrize("case", sorted(CONSTRUCTION_ERRORS))
def test_construction_errors_name_the_plugin_and_the_parameter(case):
    element, message = CONSTRUCTION_ERRORS[case]
    element = element()
    with pytest.raises(Exception, match=message):
        mi.load_dict({"type": "scene", "thing": element})


def test_wrong_shape_names_the_plugin_and_the_shape():
    """A Python emitter is told its shape only after it is built: the check is at first use."""
    scene = mi.load_dict({"type": "scene", "s": {"type": "sphere", "emitter": {"type": "photometric_area",
                                                                               "radiance": 1.0}}})
    with pytest.raises(Exception, match="photometric_area: parameter 'shape' must be a rectangle or disk"):
        scene.emitters()[0].bbox()


def test_old_names_work_one_release_with_a_deprecation_warning():
    with pytest.warns(DeprecationWarning, match="'mode' for the sampling is deprecated"):
        mi.load_dict({"type": "cylinder", "emitter": {"type": "photometric_cylinder", "mode": "planar"}})
    with pytest.warns(DeprecationWarning, match="'max_depth' is deprecated, use 'subdivision_depth'"):
        mi.load_dict(rect({"type": "photometric_area", "radiance": 1.0, "max_depth": 12}))
    with pytest.warns(DeprecationWarning, match="'max_path_depth' is deprecated, use 'max_depth'"):
        mi.load_dict({"type": "photometric_direct", "indirect": True, "max_path_depth": 3})


def surface_scene(kind, shape_to_world):
    shape = {"rectangle": "rectangle", "tube": "cylinder"}[kind]
    emitter = {"rectangle": {"type": "photometric_area", "filename": WALL},
               "tube": {"type": "photometric_cylinder", "filename": WALL}}[kind]
    return mi.load_dict({
        "type": "scene", "integrator": {"type": "direct"},
        "sensor": {"type": "perspective", "to_world": T().look_at(origin=[0, -3, 3], target=[0, 0, 0], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 24, "height": 24},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "floor": {"type": "rectangle", "to_world": T().scale(3), "bsdf": {"type": "diffuse"}},
        "lamp": {"type": shape, "to_world": shape_to_world, "emitter": emitter}})


@pytest.mark.parametrize("kind,before,after", [
    ("rectangle", lambda: T().translate([0, 0, 1.5]).rotate([1, 0, 0], 180).scale(0.3),
     lambda: T().translate([0.5, -0.2, 1.2]).rotate([1, 0, 0], 170).scale(0.3)),
    ("tube", lambda: T().translate([-0.5, 0, 1.5]).rotate([0, 1, 0], 90).scale([0.03, 0.03, 1.0]),
     lambda: T().translate([-0.3, 0.4, 1.3]).rotate([0, 1, 0], 90).scale([0.03, 0.03, 1.0]))])
def test_moving_the_shape_of_a_surface_luminaire_equals_a_fresh_load_without_recompiling(kind, before, after):
    scene = surface_scene(kind, before())
    params = mi.traverse(scene)
    mi.render(scene, seed=1)
    edited = edit_and_render(scene, params, {"lamp.to_world": after(), "lamp.emitter.scale": 2.0})
    fresh_scene = surface_scene(kind, after())
    fresh_params = mi.traverse(fresh_scene)
    fresh_params["lamp.emitter.scale"] = 2.0
    fresh_params.update()
    fresh = np.array(mi.render(fresh_scene, seed=1))
    assert edited.mean() > 0
    assert np.abs(edited - fresh).max() <= 1e-5 * fresh.max()


def floor_under(path, integrator):
    return mi.load_dict({
        "type": "scene", "integrator": integrator,
        "sensor": {"type": "orthographic",
                   "to_world": T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0]).scale([2, 2, 1]),
                   "film": {"type": "hdrfilm", "width": 32, "height": 32, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": 16}},
        "floor": {"type": "rectangle", "to_world": T().scale(2), "bsdf": {"type": "diffuse"}},
        "lamp": {"type": "photometric_point", "filename": path}})


def pose(x, z, tilt):
    return T().translate([x, 0.0, z]).rotate([1, 0, 0], 180).rotate([0, 1, 0], tilt)


def gradients(path, integrator, base=(0.2, 1.5, 20.0, 1.0), steps=(1e-2, 1e-2, 0.5, 1e-2)):
    """d(mean floor radiance)/d(x, z, tilt in degrees, scale): Dr.Jit AD and central differences
    at the same seed."""
    scene = floor_under(path, integrator)
    params = mi.traverse(scene)

    def mean(x, z, tilt, scale):
        params["lamp.to_world"] = type(params["lamp.to_world"])(pose(x, z, tilt))
        params["lamp.scale"] = scale
        params.update()
        return float(np.array(mi.render(scene, seed=5)).mean())
    fd = []
    for i, h in enumerate(steps):
        hi, lo = list(base), list(base)
        hi[i] += h
        lo[i] -= h
        fd.append((mean(*hi) - mean(*lo)) / (2 * h))
    x, z, tilt, scale = (mi.Float(v) for v in base)
    dr.enable_grad(x, z, tilt, scale)
    transform = mi.Transform4f().translate(mi.Vector3f(x, 0.0, z)).rotate(mi.Vector3f(1, 0, 0), 180.0) \
        .rotate(mi.Vector3f(0, 1, 0), tilt)
    params["lamp.to_world"] = type(params["lamp.to_world"])(transform)
    params["lamp.scale"] = scale
    params.update()
    dr.backward(dr.mean(mi.render(scene, params=params, seed=5), axis=None))
    return np.array([float(dr.grad(v)[0]) for v in (x, z, tilt, scale)]), np.array(fd)


def test_pose_and_scale_gradients_of_photometric_direct_match_finite_differences():
    """On a floor under an asymmetric file: a real one with no symmetry from the corpus, else
    the bundled wall-washer (each costs a differentiated walk's compilation, ~20 s on a cold
    2-core machine; prb below checks both)."""
    path = real_path("cu-calc__3.IES") if real_files() else WALL
    ad, fd = gradients(path, {"type": "photometric_direct"})
    assert np.all(np.abs(fd) > 1e-3)
    np.testing.assert_allclose(ad, fd, rtol=0.02)


@pytest.mark.parametrize("name", ["wallwasher.ies", "cu-calc__3.IES"])
def test_prb_gradients_of_position_scale_and_aim_match_finite_differences(name):
    """Mitsuba's prb detaches a light sample's position and evaluates the receiver's BSDF with
    it; photometric_point's eval_direction carries the receiver cosine's derivative itself, so
    position gradients under prb are right on a diffuse floor too."""
    path = WALL if name == "wallwasher.ies" else real_path(name)
    ad, fd = gradients(path, {"type": "prb", "max_depth": 2})
    assert np.all(np.abs(fd) > 1e-3)
    np.testing.assert_allclose(ad, fd, rtol=0.02)


BATWING = f"{SCENES}/luminaires/batwing.ies"


def luminaire_scene(kind, path):
    lamp = {"rectangle": {"type": "rectangle", "emitter": {"type": "photometric_area", "filename": path},
                          "to_world": T().translate([0, 0, 1.5]).rotate([1, 0, 0], 180).scale(0.3)},
            "tube": {"type": "cylinder", "emitter": {"type": "photometric_cylinder", "filename": path},
                     "to_world": T().translate([-0.5, 0, 1.5]).rotate([0, 1, 0], 90).scale([0.03, 0.03, 1.0])},
            "point": {"type": "photometric_point", "filename": path,
                      "to_world": T().translate([0, 0, 1.5]).rotate([1, 0, 0], 180)}}[kind]
    return mi.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 2},
        "sensor": {"type": "perspective", "to_world": T().look_at(origin=[0, -3, 3], target=[0, 0, 0], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 24, "height": 24},
                   "sampler": {"type": "independent", "sample_count": 8}},
        "floor": {"type": "rectangle", "to_world": T().scale(3), "bsdf": {"type": "diffuse"}},
        "lamp": lamp})


@pytest.mark.parametrize("kind", ["point", "rectangle", "tube"])
def test_changing_filename_through_traverse_equals_a_fresh_load(kind):
    """``params[...filename] = emitters.filename_value(path)`` loads the new file (its shared,
    cached solid) with the emitter's settings: the same image as the scene loaded with it."""
    scene = luminaire_scene(kind, WALL)
    params = mi.traverse(scene)
    key = "lamp.filename" if kind == "point" else "lamp.emitter.filename"
    from emitters.luminaires import filename_text
    assert filename_text(params[key]) == WALL
    before = np.array(mi.render(scene, seed=1))
    params[key] = emitters.filename_value(BATWING)
    params.update()
    edited = np.array(mi.render(scene, seed=1))
    fresh = np.array(mi.render(luminaire_scene(kind, BATWING), seed=1))
    assert abs(edited.mean() / before.mean() - 1) > 0.1          # a different luminaire
    assert np.abs(edited - fresh).max() <= 1e-5 * fresh.max()


def test_a_missing_file_through_traverse_is_refused_and_the_old_one_kept():
    scene = luminaire_scene("point", WALL)
    params = mi.traverse(scene)
    before = np.array(mi.render(scene, seed=1))
    params["lamp.filename"] = emitters.filename_value("no/such/file.ies")
    with pytest.raises(Exception, match="no/such/file.ies"):
        params.update()
    from emitters.luminaires import filename_text
    assert filename_text(mi.traverse(scene)["lamp.filename"]) == WALL
    after = np.array(mi.render(scene, seed=1))
    assert np.abs(after - before).max() <= 1e-5 * before.max()


@pytest.mark.parametrize("integrator", ["prb", "direct"])
def test_scale_alone_differentiates_through_the_short_light_sample(integrator):
    """With no pose gradient the light sample takes its short form; the floor's radiance is
    linear in ``scale``, so d(mean)/d(scale) at scale s is the mean (of a render at the gradient
    pass's seed) over s, to float32 rounding: under prb through eval_direction, which it
    recomputes the sample's value with, under Mitsuba's direct through the short form itself."""
    scene = floor_under(WALL, {"type": integrator, "max_depth": 2} if integrator == "prb" else {"type": integrator})
    params = mi.traverse(scene)
    params["lamp.to_world"] = type(params["lamp.to_world"])(pose(0.2, 1.5, 20.0))
    scale = mi.Float(1.7)
    dr.enable_grad(scale)
    params["lamp.scale"] = scale
    params.update()
    assert scene.emitters()[0]._short_form()
    image = mi.render(scene, params=params, seed=5, seed_grad=7)
    dr.backward(dr.mean(image, axis=None))
    mean = float(np.array(mi.render(scene, seed=7), dtype=np.float64).mean())     # the gradient pass's samples
    assert mean > 0
    assert float(dr.grad(scale)[0]) == pytest.approx(mean / 1.7, rel=1e-4)
