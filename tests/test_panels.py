"""photometric_panels: many rectangular luminaires as the quads of one mesh carrying one emitter.
The same light as separate photometric_area rectangles (photometric_direct), unbiased under
Mitsuba's direct (with MIS), path and light-tracing integrators, direction densities that
Mitsuba's χ² harness accepts, selection probabilities that sum to one and match the sampled
panels, edits and gradients through mi.traverse, XML through a PLY, errors that name the plugin."""

import os

import drjit as dr
import mitsuba as mi
import numpy as np

import photometry
import pytest

from conftest import SCENES, T
from _checks import direction_test, edit_and_render
from _rays import camera_rays, trace

WALL = os.path.join(SCENES, "luminaires", "wallwasher.ies")
TROFFER = os.path.join(SCENES, "luminaires", "troffer.ies")

pytestmark = pytest.mark.usefixtures("rgb")


def poses(n=6):
    """Panels of different sizes and yaws over a floor, one of them tilted."""
    out = []
    for i in range(n):
        out.append(T().translate([-2.5 + 1.0 * i, 0.5 * (i % 3) - 0.5, 2.0 + 0.1 * i]).rotate([1, 0, 0], 180 - 15 * (i == 2))
                   .rotate([0, 0, 1], 35.0 * i).scale([0.15 + 0.05 * i, 0.3, 1.0]))
    return out


DIMMING = [1.0, 0.4, 1.3, 0.0, 0.8, 2.0]


def mesh(emitter, to_worlds=None):
    from emitters.panels import panels_mesh
    return panels_mesh(mi, [np.array(t.matrix) for t in (to_worlds or poses())], emitter,
                       bsdf={"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.3}})


def scene(lights, res=32, box=True):
    base = {"type": "scene",
            "sensor": {"type": "perspective", "to_world": T().look_at(origin=[0, -6, 5], target=[0, 0, 0], up=[0, 0, 1]),
                       "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"}}},
            "floor": {"type": "rectangle", "to_world": T().scale(5), "bsdf": {"type": "diffuse"}},
            "box": {"type": "cube", "to_world": T().translate([0.5, 0.0, 0.5]).scale(0.5)}}
    if not box:
        del base["box"]
    base.update(lights)
    return mi.load_dict(base)


def panels(filename=WALL, dimming=DIMMING, **options):
    emitter = {"type": "photometric_panels", "dimming": " ".join(map(str, dimming)), **options}
    if filename:
        emitter["filename"] = filename
    return {"panels": mesh(emitter)}


def rectangles(filename=WALL, dimming=DIMMING):
    out = {}
    for i, (pose, k) in enumerate(zip(poses(), dimming)):
        emitter = {"type": "photometric_area", "scale": k}
        emitter.update({"filename": filename} if filename else {"radiance": 1.0})
        out[f"r{i}"] = {"type": "rectangle", "to_world": pose, "emitter": emitter,
                        "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.3}}}
    return out


def render(s, integrator, spp, seed=0):
    return np.array(mi.render(s, integrator=mi.load_dict(integrator), spp=spp, seed=seed), dtype=np.float64)


@pytest.mark.parametrize("filename", [WALL, None], ids=["wall-washer", "Lambertian"])
def test_panels_are_one_emitter_and_the_same_light_as_separate_rectangles(filename):
    """photometric_direct walks every panel's bintree as it walks separate rectangles'; the mesh
    holds the corners in float32, the rectangles' to_world in float64 (measured: 3e-6 of the
    largest pixel)."""
    separate, mesh_scene = scene(rectangles(filename)), scene(panels(filename))
    assert len(separate.emitters()) == 6 and len(mesh_scene.emitters()) == 1
    a = render(separate, {"type": "photometric_direct"}, 4)
    b = render(mesh_scene, {"type": "photometric_direct"}, 4)
    assert a.mean() > 0
    np.testing.assert_allclose(b, a, rtol=1e-4, atol=1e-4 * a.max())


def test_photometric_direct_counts_the_panels_work_as_the_rectangles():
    """illuminance(stats=True): the shadow rays, leaves and refinements over a panel mesh (walked in
    one symbolic loop, its counters carried out of it) are the separate rectangles' own."""
    from emitters.tools.illuminance import receivers
    points = np.array([[0.0, 0.0, 0.0], [-1.5, 0.0, 1.0], [2.0, -0.5, 1.9], [-2.4, 0.4, 0.2]])
    integrator = mi.load_dict({"type": "photometric_direct"})
    out = []
    for lights in (panels(), rectangles()):
        value, counts = integrator.illuminance(scene(lights), receivers(mi, dr, points, (0, 0, 1)), stats=True)
        out.append((np.array(value), {k: np.array(c) for k, c in counts.items()}))
    (a, ca), (b, cb) = out
    np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-4 * b.max())
    assert ca["rays"].sum() > 0 and ca["leaves"].sum() > 0
    for key in ("rays", "leaves", "refined"):
        np.testing.assert_array_equal(ca[key], cb[key])


@pytest.mark.parametrize("filename", [None, WALL], ids=["Lambertian", "wall-washer"])
@pytest.mark.parametrize("options", [{}, {"selection": "uniform"}], ids=["grid", "uniform"])
def test_selection_is_unbiased_with_mis_and_the_grid_beats_separate_emitters(options, filename):
    """Mitsuba's direct integrator with one emitter and one BSDF sample (MIS: pdf_direction of
    the panel a BSDF ray hits), 16 independent traces of the camera rays of a 32 × 32 view at 16
    a pixel, against photometric_direct on the same rays with point_ratio 50 (by default it
    takes a panel farther than 5 sizes as a point, the lighting five-times rule: −0.65 % on
    these wall-washers' floor, measured; at 50, +0.07 ± 0.04 %): the mean difference within 3
    standard errors (and, for the wall-washers, 0.2 % for the walk's leaf-centre radiance); the
    six separate rectangles alike. With the grid selection (the default), the per-pixel MSE (against photometric_direct
    on each pixel's rays) at least 3× lower than the separate rectangles' (Mitsuba's uniform
    choice of emitter; measured 300× Lambertian, 30× wall-washers; uniform selection: the same
    MSE as separate emitters)."""
    out = {}
    slack = 1e-5 if filename is None else 2e-3
    pixels, per_pixel, seeds = 32 * 32, 16, 16
    for name, lights in (("separate", rectangles(filename)), ("panels", panels(filename, **options))):
        s = scene(lights, box=False)
        ray = camera_rays(s, res=32, per_pixel=per_pixel)
        img = trace(s, {"type": "direct", "emitter_samples": 1, "bsdf_samples": 1}, ray, repeats=seeds)
        ref = trace(s, {"type": "photometric_direct"}, ray)[0].reshape(pixels, per_pixel).mean(-1)
        means = img.mean(axis=1)
        mse = ((img.reshape(seeds, pixels, per_pixel).mean(-1) - ref) ** 2).mean()
        out[name] = dict(mean=means.mean(), se=means.std(ddof=1) / np.sqrt(seeds), mse=mse)
    exact = trace(s, {"type": "photometric_direct", "point_ratio": 50.0}, ray).mean()
    for name, r in out.items():
        assert abs(r["mean"] - exact) <= 3 * r["se"] + slack * exact, (name, exact, out)
    if options.get("selection", "grid") == "grid":
        assert out["separate"]["mse"] > 3.0 * out["panels"]["mse"], out


def test_light_tracing_and_path_tracing_agree():
    """ptracer picks a panel in proportion to its flux (an exact pdf) and names it in the
    position sample's uv, which its connection to the sensor reads back."""
    s = scene(panels(), res=24)
    light = render(s, {"type": "ptracer", "max_depth": 2}, 256)
    path = render(s, {"type": "path", "max_depth": 2}, 256)
    assert path.mean() > 0
    assert abs(light.mean() / path.mean() - 1) < 0.02


# (Closer under panel 1, the far panels are seen so near grazing that the harness's cells cut
# them into slivers: Mitsuba's own area light on the same mesh fails there as well.)
CHI2_RECEIVERS = {"under a panel": ((-1.5, 0.0, 1.2), (0.0, 0.0, 1.0)),
                  "between panels": ((0.0, 0.2, 0.3), (0.0, 0.0, 1.0)),
                  "tilted, far": ((1.0, 3.0, -2.0), (0.3, -0.5, 0.8))}


# The grid (the default: cached cells alone) from every receiver; its leading panels by exact
# weight, the light tree (leaves of 8, and of 1), the uniform choice and Mitsuba's own area light
# (the harness's control) from the receiver between the panels, where every panel is seen.
CHI2_CASES = {f"grid-{r}": ({}, r) for r in sorted(CHI2_RECEIVERS)}
CHI2_CASES.update({"grid, 2 leading-between panels": ({"leading": 2}, "between panels"),
                   "tree-between panels": ({"selection": "tree"}, "between panels"),
                   "uniform-between panels": ({"selection": "uniform"}, "between panels"),
                   "tree-1-between panels": ({"selection": "tree", "cluster": 1}, "between panels"),
                   "Mitsuba area (control)-between panels": (None, "between panels")})


@pytest.mark.parametrize("options,receiver", list(CHI2_CASES.values()), ids=list(CHI2_CASES))
def test_direction_sampling_passes_chi2(options, receiver):
    p, n = CHI2_RECEIVERS[receiver]
    emitter = {"type": "area", "radiance": 1.0} if options is None else \
        {"type": "photometric_panels", "filename": WALL, "dimming": "1 0.4 1.3 0.2 0.8 2", **options}
    test = direction_test(mesh(emitter), p, n)
    assert test.run(significance_level=0.01), f"{options} from {receiver}: p = {test.p_value:.3g}\n{test.messages}"


@pytest.mark.parametrize("options", [{}, {"leading": 2}, {"selection": "tree"}], ids=["grid", "grid-2", "tree"])
def test_selection_probabilities_sum_to_one_and_match_the_sampled_panels(options):
    """At receivers near and far, the probabilities of all six panels sum to 1, and the panels
    that sample_direction picks (named in ds.uv) follow them (Mitsuba's χ² on the index line)."""
    from mitsuba.chi2 import ChiSquareTest, LineDomain
    s = scene(panels(dimming=[1.0, 0.4, 1.3, 0.2, 0.8, 2.0], **options))
    em = s.emitters()[0]
    for p, n in [((-1.5, 0.0, 1.7), (0, 0, 1)), ((0.2, 0.1, 0.0), (0, 0, 1)), ((4.0, 3.0, -6.0), (0.6, 0, 0.8))]:
        def at(width):
            it = dr.zeros(mi.SurfaceInteraction3f, width)
            it.p, it.n = mi.Point3f(*p), mi.Normal3f(*n)
            it.sh_frame = mi.Frame3f(it.n)
            return it
        probs = np.array([float(em.selection_pdf(at(1), mi.UInt32(i))[0]) for i in range(6)])
        assert probs.sum() == pytest.approx(1.0, rel=1e-5) and probs.min() > 0

        def sample(u):
            ds, _ = em.sample_direction(at(dr.width(u)), mi.Point2f(u.x, u.y))
            return mi.Vector1f(dr.floor(0.5 * ds.uv.x) + 0.5)

        def pdf(x):
            return dr.gather(mi.Float, mi.Float(probs), mi.UInt32(dr.clip(x, 0.0, 5.999)))
        test = ChiSquareTest(LineDomain(bounds=[0.0, 6.0]), sample, pdf, sample_dim=2, sample_count=200_000,
                             res=6, ires=4)
        assert test.run(significance_level=0.01), test.messages


def test_dimming_and_corners_are_edited_through_traverse_without_recompiling():
    """A new dimming and a moved panel (its four corners in the mesh's vertex_positions) render as
    the scene built with them, with no new kernel for the new values."""
    emitter = {"type": "photometric_panels", "filename": WALL}
    base = {"type": "scene", "integrator": {"type": "path", "max_depth": 2},
            "sensor": {"type": "perspective", "to_world": T().look_at(origin=[0, -6, 5], target=[0, 0, 0], up=[0, 0, 1]),
                       "film": {"type": "hdrfilm", "width": 24, "height": 24},
                       "sampler": {"type": "independent", "sample_count": 4}},
            "floor": {"type": "rectangle", "to_world": T().scale(5), "bsdf": {"type": "diffuse"}}}
    s = mi.load_dict(dict(base, panels=mesh(emitter)))
    params = mi.traverse(s)
    assert {"panels.emitter.dimming", "panels.emitter.scale", "panels.vertex_positions"} <= set(params.keys())
    mi.render(s, seed=1)
    moved = poses()
    moved[4] = T().translate([1.0, 1.0, 2.3]).rotate([1, 0, 0], 160).scale([0.3, 0.2, 1.0])
    from emitters.panels import panel_arrays
    vertices, _, _ = panel_arrays([np.array(t.matrix) for t in moved])
    edited = edit_and_render(s, params, {"panels.emitter.dimming": mi.Float(DIMMING),
                                         "panels.vertex_positions": mi.Float(vertices.astype(np.float32).ravel())})
    fresh = mi.load_dict(dict(base, panels=mesh(dict(emitter, dimming=" ".join(map(str, DIMMING))), moved)))
    expected = np.array(mi.render(fresh, seed=1))
    assert expected.mean() > 0
    assert np.abs(edited - expected).max() <= 1e-5 * expected.max()


def test_prb_gradients_with_respect_to_dimming_and_a_panel_position_equal_finite_differences():
    """prb through the light tree: d(mean floor radiance)/d(dimming of panel 1) and /d(x of panel
    2's corners) within 2 % (dimming) and 3 % (position) of central differences at the gradient pass's seed (Mitsuba keeps
    the primal and gradient seeds apart; differences at the primal's would add its noise). The camera is under the
    panels: prb leaves out the change of what a moving silhouette hides."""
    to_worlds = [T().translate([x, 0.3 * i, 1.6]).rotate([1, 0, 0], 180).rotate([0, 0, 1], 25.0 * i).scale([0.2, 0.3, 1])
                 for i, x in enumerate([-0.8, 0.0, 0.9])]
    s = mi.load_dict({"type": "scene", "integrator": {"type": "prb", "max_depth": 2},
                      "sensor": {"type": "orthographic",
                                 "to_world": T().look_at(origin=[0, 0, 1], target=[0, 0, 0], up=[0, 1, 0]).scale([2, 2, 1]),
                                 "film": {"type": "hdrfilm", "width": 32, "height": 32, "rfilter": {"type": "box"}},
                                 "sampler": {"type": "independent", "sample_count": 64}},
                      "floor": {"type": "rectangle", "to_world": T().scale(2), "bsdf": {"type": "diffuse"}},
                      "panels": mesh({"type": "photometric_panels", "filename": WALL, "selection": "tree"}, to_worlds)})
    params = mi.traverse(s)
    vertices = np.array(params["panels.vertex_positions"]).reshape(-1, 3)

    def state(dim, dx):
        v = vertices.copy()
        v[8:12, 0] += dx
        return mi.Float(np.array([1.0, dim, 1.0], dtype=np.float32)), mi.Float(v.astype(np.float32).ravel())

    def mean(dim=1.0, dx=0.0):
        params["panels.emitter.dimming"], params["panels.vertex_positions"] = state(dim, dx)
        params.update()
        # the primal at the gradient pass's seed: the same sample positions as the AD below
        return float(np.array(mi.render(s, params, seed=2, seed_grad=3), dtype=np.float64).mean())
    fd_dim = (mean(dim=1.05) - mean(dim=0.95)) / 0.1
    fd_x = (mean(dx=0.01) - mean(dx=-0.01)) / 0.02
    dim, pos = state(1.0, 0.0)
    dr.enable_grad(dim, pos)
    params["panels.emitter.dimming"], params["panels.vertex_positions"] = dim, pos
    params.update()
    dr.backward(dr.mean(mi.render(s, params, seed=1, seed_grad=2), axis=None))
    grad_x = float(np.array(dr.grad(pos)).reshape(-1, 3)[8:12, 0].sum())
    assert abs(fd_dim) > 0.01 and abs(fd_x) > 0.01
    assert float(dr.grad(dim)[1]) == pytest.approx(fd_dim, rel=0.02)
    # prb's estimate of a moving emitter (the light tree's probabilities move with it) is
    # within 2.1 % here at matched seeds: the 3 % prb standard of the rotation tests
    assert grad_x == pytest.approx(fd_x, rel=0.03)


def test_panels_load_from_xml_through_a_ply(tmp_path):
    from emitters.panels import write_panels_ply
    write_panels_ply(tmp_path / "panels.ply", [np.array(t.matrix) for t in poses()])
    (tmp_path / "panels.xml").write_text(f"""<scene version="3.0.0">
    <shape type="rectangle"><transform name="to_world"><scale value="5"/></transform></shape>
    <shape type="ply" id="ceiling"><string name="filename" value="{tmp_path / 'panels.ply'}"/>
        <emitter type="photometric_panels"><string name="filename" value="{WALL}"/>
            <string name="dimming" value="{' '.join(map(str, DIMMING))}"/></emitter>
    </shape>
    <sensor type="perspective"><transform name="to_world"><lookat origin="0, -6, 5" target="0, 0, 0" up="0, 0, 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/>
            <rfilter type="box"/></film></sensor>
</scene>""")
    from_xml = mi.load_file(str(tmp_path / "panels.xml"))
    assert "ceiling.emitter.dimming" in mi.traverse(from_xml).keys()
    a = render(from_xml, {"type": "photometric_direct"}, 4)
    b = render(scene({"panels": mesh({"type": "photometric_panels", "filename": WALL,
                                      "dimming": " ".join(map(str, DIMMING))})}), {"type": "photometric_direct"}, 4)
    # (this scene has no box; the floors agree away from it only where the box casts no shadow)
    assert a.mean() > 0
    lit = b > 0.05 * b.max()
    assert np.median(np.abs(a[lit] / b[lit] - 1)) < 1e-4


def test_a_mesh_that_is_not_panels_is_refused_with_the_reason(tmp_path):
    bad = {"cube": {"type": "cube", "emitter": {"type": "photometric_panels", "filename": WALL}},
           "sphere": {"type": "sphere", "emitter": {"type": "photometric_panels", "filename": WALL}}}
    messages = {"cube": "has its faces in another order", "sphere": "must be a mesh of panels .*, not a sphere"}
    for name, shape in bad.items():
        s = mi.load_dict({"type": "scene", "shape": shape})
        with pytest.raises(Exception, match=messages[name]) as info:
            mi.traverse(s)
        assert "photometric_panels" in str(info.value)
    from emitters.panels import check_layout, panel_arrays
    vertices, faces, uv = panel_arrays([np.array(t.matrix) for t in poses(2)])
    with pytest.raises(Exception, match="no texture coordinates"):
        check_layout(vertices, faces, None, "'m'")
    skew = vertices.copy()
    skew[2] += [0.2, 0.0, 0.0]
    with pytest.raises(Exception, match="not a parallelogram"):
        check_layout(skew, faces, uv, "'m'")
    with pytest.raises(Exception, match="other texture coordinates"):
        check_layout(vertices, faces, uv[::-1], "'m'")


@pytest.mark.parametrize("extra,message", [
    ({"selection": "best"}, "parameter 'selection' must be one of"),
    ({"cluster": 0}, "parameter 'cluster' must be an integer in 1..64"),
    ({"leading": -1}, "parameter 'leading' must be an integer in 0..16, got -1"),
    ({"dimming": "1 2"}, "parameter 'dimming' must be 6 numbers \\(one per panel\\), got 2"),
    ({"dimming": "1 2 3 4 5 -1"}, "parameter 'dimming' must not be negative \\(panel 5: -1\\)"),
    ({"dimming": "1 2 x"}, "parameter 'dimming' must be numbers"),
])
def test_construction_errors_name_the_plugin_and_the_parameter(extra, message):
    with pytest.raises(Exception, match=message) as info:
        mi.traverse(scene({"panels": mesh(dict({"type": "photometric_panels", "filename": WALL}, **extra))}))
    assert "photometric_panels" in str(info.value)


def test_every_integrator_sees_the_same_light():
    """direct (MIS), path, volpath and prb: the same mean image within 1 % at 64 spp."""
    s = scene(panels(), res=24)
    direct = render(s, {"type": "direct"}, 64)
    for other in ("path", "volpath", "prb"):
        value = render(s, {"type": other, "max_depth": 2}, 64)
        assert abs(value.mean() / direct.mean() - 1) < 0.01, other


def test_spectral_variant_gives_the_light_of_separate_rectangles_and_of_rgb():
    import emitters
    LUMA = np.array(photometry.LUMA)
    rgb = render(scene(panels(), res=24), {"type": "photometric_direct"}, 4)
    mi.set_variant("llvm_ad_spectral")
    try:
        emitters.register()
        a = render(scene(panels(), res=24), {"type": "photometric_direct"}, 4)
        b = render(scene(rectangles(), res=24), {"type": "photometric_direct"}, 4)
    finally:
        mi.set_variant("llvm_ad_rgb")
        emitters.register()
    np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-4 * b.max())
    assert abs((a[..., :3] @ LUMA).mean() / (rgb[..., :3] @ LUMA).mean() - 1) < 0.02


@pytest.mark.parametrize("bad", ["panels", "area"])
def test_a_broken_luminaire_raises_once_then_leaves_other_scenes_alone(bad):
    """Dr.Jit traces every live emitter into every render: a luminaire whose first-use check failed
    raises in the render that used it first, then emits nothing (a warning says so), so that while
    it lives other scenes still render."""
    if bad == "panels":
        broken = scene({"panels": mesh({"type": "photometric_panels", "filename": WALL, "dimming": "1 2"})}, res=8)
    else:
        broken = mi.load_dict({"type": "scene", "s": {"type": "sphere", "emitter": {"type": "photometric_area",
                                                                                    "radiance": 1.0}}})
    good = scene(panels(), res=16)
    with pytest.raises(Exception) as info:
        render(good, {"type": "direct"}, 4)
    assert "must be" in str(info.value.__cause__ or info.value)
    expected = render(scene(panels(), res=16), {"type": "direct"}, 4, seed=3)
    assert render(good, {"type": "direct"}, 4, seed=3) == pytest.approx(expected, rel=1e-5)
    assert broken.emitters()[0] is not None


def test_the_panel_office_lights_its_work_plane_as_the_point_office():
    """scenes/office_panels.xml (troffers, asymmetric wall-washers and downlights as three panel
    meshes, from their PLYs) against scenes/office_photometric.xml (the same luminaires as points):
    lux on a 12 × 8 work-plane grid within 2 % at every point (measured: 0.990–1.000, the panels'
    near field), so the panels' poses, frames and scales follow the points'."""
    from emitters.tools.illuminance import compute, grid_points
    points, *_ = grid_points(2, 0.8, (-5.5, 5.5, -3.5, 3.5), 12, 8)
    points = points.reshape(-1, 3)
    lux = {}
    for name in ("office_photometric", "office_panels"):
        s = mi.load_file(os.path.join(SCENES, f"{name}.xml"))
        lux[name] = compute(mi, dr, s, mi.load_dict({"type": "photometric_direct"}), points, (0, 0, 1))
    assert len(s.emitters()) == 3 and lux["office_photometric"].min() > 300
    ratio = lux["office_panels"] / lux["office_photometric"]
    assert 0.98 < ratio.min() and ratio.max() < 1.02, (ratio.min(), ratio.max())


def test_a_refused_dimming_set_right_through_traverse_renders_as_a_fresh_scene():
    """An edit is a new try: the mesh refused for its dimming string (and dark since) is checked
    again after ``params.update()``, and then renders as the scene built right."""
    s = scene({"panels": mesh({"type": "photometric_panels", "filename": WALL, "dimming": "1 2"})}, res=16)
    with pytest.raises(Exception) as info:
        render(s, {"type": "direct"}, 4)
    assert "parameter 'dimming' must be 6 numbers" in str(info.value.__cause__ or info.value)
    params = mi.traverse(s)
    params["panels.emitter.dimming"] = mi.Float(DIMMING)
    params.update()
    fresh = render(scene(panels(), res=16), {"type": "direct"}, 4, seed=2)
    assert fresh.mean() > 0
    np.testing.assert_allclose(render(s, {"type": "direct"}, 4, seed=2), fresh, rtol=1e-5, atol=1e-6 * fresh.max())
