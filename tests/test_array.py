"""photometric_array: many point luminaires as one emitter, each light sample's luminaire chosen
by importance. Same light as the separate luminaires (photometric_direct: bit for bit), unbiased
under Mitsuba's direct and light-tracing integrators, selection probabilities that Mitsuba's χ²
harness accepts and that equal an independent float64 computation, members edited through
mi.traverse, construction errors that name the plugin."""

import os

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from conftest import SCENES, T

WALL = os.path.join(SCENES, "luminaires", "wallwasher.ies")
TROFFER = os.path.join(SCENES, "luminaires", "troffer.ies")

pytestmark = pytest.mark.usefixtures("rgb")


def members(n=6):
    """Asymmetric and quadrant files, different scales, yaws and a warm tint."""
    out = {}
    for i in range(n):
        m = {"type": "photometric_point", "filename": WALL if i % 2 else TROFFER, "scale": 1.0 + 0.3 * i,
             "to_world": T().translate([-3.0 + 1.2 * i, 0.6 * (i % 3) - 0.6, 2.5]).rotate([1, 0, 0], 180)
             .rotate([0, 0, 1], 40.0 * i)}
        if i == 3:
            m["intensity"] = {"type": "rgb", "value": [1.0, 0.8, 0.6]}
        out[f"m{i}"] = m
    return out


def scene(array, res=32, lamps=None, **options):
    base = {"type": "scene",
            "sensor": {"type": "perspective", "to_world": T().look_at(origin=[0, -6, 5], target=[0, 0, 0], up=[0, 0, 1]),
                       "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"}}},
            "floor": {"type": "rectangle", "to_world": T().scale(5), "bsdf": {"type": "diffuse"}},
            "box": {"type": "cube", "to_world": T().translate([0.5, 0.0, 0.5]).scale(0.5)}}
    lamps = lamps or members()
    if array:
        base["lamps"] = dict({"type": "photometric_array"}, **options, **lamps)
    else:
        base.update(lamps)
    return mi.load_dict(base)


def render(s, integrator, spp, seed=0):
    return np.array(mi.render(s, integrator=mi.load_dict(integrator), spp=spp, seed=seed), dtype=np.float64)


def test_an_array_is_one_emitter_and_the_same_light_as_its_members():
    separate, array = scene(False), scene(True)
    assert len(separate.emitters()) == 6 and len(array.emitters()) == 1
    a = render(separate, {"type": "photometric_direct"}, 4)
    b = render(array, {"type": "photometric_direct"}, 4)
    assert a.mean() > 0
    np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-6 * a.max())


@pytest.mark.parametrize("options,gain", [({}, 3.0), ({"selection": "tree", "cluster": 4}, 3.0),
                                          ({"selection": "tree", "cluster": 1}, 2.0), ({"selection": "exact"}, 3.0)])
def test_importance_selection_is_unbiased_and_beats_uniform_selection(options, gain):
    """Mitsuba's direct integrator, 16 seeds × 16 spp, against photometric_direct's noise-free
    image at the same seed and spp (the same pixel positions, so what differs is the light
    sampling alone): the array's mean difference within 3 standard errors of zero, and its MSE
    several times lower than the six separate luminaires' (Mitsuba's uniform choice). A tree of
    single-luminaire leaves estimates each file by its largest intensity over C at each γ, which
    these strongly asymmetric, yawed wall-washers defeat in part (measured: 2.4× lower MSE; with
    leaves of 4, whose luminaires are chosen by their exact illuminance, ≥ 3×)."""
    out = {}
    for array in (False, True):
        s = scene(array, **(options if array else {}))
        diffs, errs = [], []
        for k in range(16):
            img = render(s, {"type": "direct"}, 16, seed=k)
            ref = render(s, {"type": "photometric_direct"}, 16, seed=k)
            diffs.append(img.mean() - ref.mean())
            errs.append(((img - ref) ** 2).mean())
        out[array] = (np.mean(diffs), np.std(diffs, ddof=1) / 4.0, np.mean(errs), ref.mean())
    bias, se, mse, level = out[True]
    assert abs(bias) <= 3 * se + 1e-5 * level, out
    assert out[False][2] > gain * mse, out


def test_light_tracing_through_an_array_matches_path_tracing():
    """ptracer picks a member in proportion to its flux (an exact pdf) and connects from its position."""
    s = scene(True, res=24)
    light = render(s, {"type": "ptracer", "max_depth": 2}, 256)
    path = render(s, {"type": "path", "max_depth": 2}, 256)
    assert abs(light.mean() / path.mean() - 1) < 0.02


def nearest_texel(table, local):
    """The octahedral-map texel of a unit direction (float64, written from the map's definition:
    (x, y) / (|x| + |y| + |z|), the lower half folded over the diagonals)."""
    x, y, z = local / np.abs(local).sum()
    if z < 0:
        x, y = (1.0 - abs(y)) * np.sign(x), (1.0 - abs(x)) * np.sign(y)
    size = table.shape[0]
    return float(table[min(int((y + 1.0) * 0.5 * size), size - 1), min(int((x + 1.0) * 0.5 * size), size - 1)])


def independent_weights(s, p, n, tabulated=False):
    """float64 exact selection weights at p with normal n: Y·I(ω)/d²·(max(n·ω, 0) + 0.05), I from
    each member's solid (numpy; ``tabulated``: the grid's table of it, nearest texel), Y its
    scale × colour norm."""
    em = s.emitters()[0]
    from photometry.solid import evaluate_many
    from emitters.sampling.frames import luminaire_frame
    w = []
    for m in em.members:
        pose = np.array(mi.traverse(s)[f"lamps.{em.names[em.members.index(m)]}.to_world"].matrix).reshape(4, 4)
        pos = pose[:3, 3]
        d = pos - p
        dist = np.linalg.norm(d)
        rows = luminaire_frame(pose[:3, :3])
        local = rows @ (-d / dist)
        if tabulated:
            from emitters.sampling.lightgrid import candela_table
            cd = nearest_texel(candela_table(m.solid), local)
        else:
            cd = float(evaluate_many(m.solid, local[None, :])[0])
        y = float(np.array(m.scale * m.color_norm).ravel()[0])
        from emitters.luminaires import texture_luminance
        y *= texture_luminance(m.intensity)
        w.append(y * cd / dist ** 2 * (max(np.dot(n, d / dist), 0.0) + 0.05))
    return np.array(w)


def independent_probabilities(s, p, n):
    """float64 probabilities of the array's selection: exact (the weights normalised) or the
    tree's (the product of float64 child importances along each leaf's path, times the exact
    share inside the leaf)."""
    em = s.emitters()[0]
    w = independent_weights(s, p, n, tabulated=em.selection == "grid")
    if em.selection == "exact":
        return w / w.sum()
    if em.selection == "grid":
        # α = the larger of (1 − 10⁻³) × the leaders' exact weight against the cell's cached
        # weight of the others and their cached share, split by their exact weights; 1 − α by
        # the cached pmf
        from emitters.sampling.lightgrid import BUCKETS
        grid = em.grid.numpy
        # the row: the cell holding p (x fastest), then the bucket of n's dominant axis and sign
        ix, iy, iz = np.clip(np.floor((p - grid["lo"]) / grid["size"]), 0, grid["dims"] - 1).astype(int)
        axis = int(np.argmax(np.abs(n)))
        row = ((iz * grid["dims"][1] + iy) * grid["dims"][0] + ix) * BUCKETS + 2 * axis + int(n[axis] < 0)
        near = grid["near"][row]
        alpha = max((1.0 - 1e-3) * w[near].sum() / (w[near].sum() + float(grid["others"][row])),
                    float(grid["alpha"][row]))
        probs = (1.0 - alpha) * grid["pmf"][row].astype(np.float64)
        probs[near] += alpha * w[near] / w[near].sum()
        return probs
    from emitters.sampling.lighttree import importance_numpy
    tree = em.tree.numpy
    probs = np.zeros(len(w))
    for path in tree["leaves"]:
        prob = 1.0
        for node, nxt in zip(path[:-1], path[1:]):
            left = tree["child"][node]
            a, b = (importance_numpy(tree, c, p, n) for c in (left, left + 1))
            prob *= a / (a + b) if nxt == left else b / (a + b)
        leaf = path[-1]
        members = tree["order"][tree["first"][leaf]:tree["first"][leaf] + tree["count"][leaf]]
        probs[members] = prob * w[members] / w[members].sum()
    return probs


@pytest.mark.parametrize("options", [{}, {"selection": "exact"}, {"selection": "tree", "cluster": 1},
                                     {"selection": "tree", "cluster": 2}, {"selection": "tree", "cluster": 4}])
def test_selection_probabilities_pass_chi2_and_equal_a_float64_computation(options):
    """The grid (its default: four of the six by their exact weights, two from the cached table),
    exact selection, and the light tree with leaves of one luminaire (three levels here), of
    two, and of four (its default, 16, holds all six in one leaf: the exact choice)."""
    from mitsuba.chi2 import ChiSquareTest, LineDomain
    s = scene(True, **options)
    em = s.emitters()[0]
    n_members = len(em.members)
    p, n = np.array([0.4, -0.3, 0.0]), np.array([0.0, 0.0, 1.0])

    def at(count):
        it = dr.zeros(mi.SurfaceInteraction3f, count)
        it.p = mi.Point3f(*[float(c) for c in p])
        it.n = mi.Normal3f(*[float(c) for c in n])
        return it
    probs = np.array([float(np.array(q)[0]) for q in em.selection_pdfs(at(1))])
    np.testing.assert_allclose(probs, independent_probabilities(s, p, n), rtol=2e-3)
    assert probs.sum() == pytest.approx(1.0, abs=1e-6)

    def sample(u):
        ds, _ = em.sample_direction(at(dr.width(u)), mi.Point2f(u.x, u.y))
        return mi.Vector1f(ds.uv.x + 0.5)

    def pdf(x):
        index = mi.UInt32(dr.clip(x, 0.0, n_members - 1e-3))      # LineDomain passes the coordinate
        return dr.gather(mi.Float, mi.Float(probs), index)
    test = ChiSquareTest(LineDomain(bounds=[0.0, float(n_members)]), sample, pdf, sample_dim=2,
                         sample_count=200_000, res=n_members, ires=4)
    assert test.run(significance_level=0.01), test.messages


def test_members_are_edited_through_traverse_like_separate_luminaires():
    s = scene(True)
    params = mi.traverse(s)
    assert {"lamps.m0.scale", "lamps.m0.to_world", "lamps.m0.filename"} <= set(params.keys())
    params["lamps.m2.scale"] = 3.0
    params["lamps.m4.to_world"] = type(params["lamps.m4.to_world"])(T().translate([1.0, 1.0, 2.0]).rotate([1, 0, 0], 160))
    params.update()
    edited = render(s, {"type": "photometric_direct"}, 4)
    fresh_members = members()
    fresh_members["m2"]["scale"] = 3.0
    fresh_members["m4"]["to_world"] = T().translate([1.0, 1.0, 2.0]).rotate([1, 0, 0], 160)
    fresh = scene(False, lamps=fresh_members)
    expected = render(fresh, {"type": "photometric_direct"}, 4)
    np.testing.assert_allclose(edited, expected, rtol=1e-5, atol=1e-5 * expected.max())


def test_an_array_loads_from_xml(tmp_path):
    path = tmp_path / "array.xml"
    path.write_text(f"""<scene version="3.0.0">
    <shape type="rectangle"><transform name="to_world"><scale value="4"/></transform></shape>
    <emitter type="photometric_array" id="lamps">
        <emitter type="photometric_point" id="a"><string name="filename" value="{TROFFER}"/>
            <transform name="to_world"><rotate x="1" angle="180"/><translate x="-1" z="2.5"/></transform></emitter>
        <emitter type="photometric_point" id="b"><string name="filename" value="{WALL}"/>
            <transform name="to_world"><rotate x="1" angle="180"/><translate x="1" z="2.5"/></transform></emitter>
    </emitter>
</scene>""")
    s = mi.load_file(str(path))
    assert len(s.emitters()) == 1 and len(s.emitters()[0].members) == 2
    assert {"lamps.a.to_world", "lamps.b.to_world"} <= set(mi.traverse(s).keys())


@pytest.mark.parametrize("extra,message", [
    ({}, "needs at least one nested photometric_point"),
    ({"x": {"type": "point"}}, "must be a photometric_point emitter"),
    ({"selection": "best"}, "must be one of"),
    ({"cluster": 0}, "parameter 'cluster' must be an integer in 1..64"),
    ({"leading": 17}, "parameter 'leading' must be an integer in 0..16, got 17"),
])
def test_construction_errors_name_the_plugin_and_the_parameter(extra, message):
    lamps = {} if not extra or "x" in extra else {"a": {"type": "photometric_point", "filename": WALL}}
    with pytest.raises(Exception, match=message) as info:
        mi.load_dict({"type": "scene", "lamps": dict({"type": "photometric_array"}, **lamps, **extra)})
    assert "photometric_array" in str(info.value)


def test_several_files_are_read_from_one_stacked_texture_as_from_their_own():
    """Members of three kinds (two files, one of them also warm-tinted) read their candela from one
    stacked octahedral texture; it equals each member's own solid to float32 rounding."""
    s = scene(True)
    em = s.emitters()[0]
    em._prepare()
    assert len(em.kinds) == 3 and em.stack is not None
    rng = np.random.default_rng(3)
    d = rng.normal(size=(4096, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    local = mi.Vector3f(*[mi.Float(d[:, k].astype(np.float32)) for k in range(3)])
    for i, m in enumerate(em.members):
        stacked = np.array(em._candela_of(mi.UInt32(i), local, mi.Bool(True)))
        own = np.array(m.solid.evaluate(local))
        assert own.max() > 0
        np.testing.assert_allclose(stacked, own, rtol=1e-4, atol=1e-5 * own.max())


def _member_scene(selection, spp):
    arr = {"type": "photometric_array", "selection": selection}
    for i, (x, f) in enumerate([(-0.8, TROFFER), (0.3, WALL), (1.0, TROFFER)]):
        arr[f"m{i}"] = {"type": "photometric_point", "filename": f,
                        "to_world": T().translate([x, 0.2 * i, 1.6]).rotate([1, 0, 0], 180).rotate([0, 1, 0], 10.0 * i)}
    s = mi.load_dict({"type": "scene", "integrator": {"type": "prb", "max_depth": 2},
                      "sensor": {"type": "orthographic",
                                 "to_world": T().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0]).scale([2, 2, 1]),
                                 "film": {"type": "hdrfilm", "width": 32, "height": 32, "rfilter": {"type": "box"}},
                                 "sampler": {"type": "independent", "sample_count": spp}},
                      "floor": {"type": "rectangle", "to_world": T().scale(2), "bsdf": {"type": "diffuse"}}, "lamps": arr})
    return s, mi.traverse(s)


def _member_pose(x):
    return mi.Transform4f().translate(mi.Vector3f(x, 0.2, 1.6)).rotate(mi.Vector3f(1, 0, 0), 180.0) \
        .rotate(mi.Vector3f(0, 1, 0), 10.0)


@pytest.mark.parametrize("selection,spp", [("grid", 256), ("tree", 64)])
def test_prb_gradient_with_respect_to_a_member_position_equals_finite_differences(selection, spp):
    """Mitsuba's prb through the array's selection: d(mean floor radiance)/d(x of the
    wall-washer member) within 2 % of central differences (measured: the tree 0.01 %, the
    grid 0.5 %). The differences are the tree's at the same seeds: its weights move
    continuously with the member, so both sides sample alike. The grid's choice between its
    leaders and its cached table moves with the member too, and a few samples that change side
    make its own difference noisier than the gradient (5 % at 1024 spp); the mean image, and so
    the derivative, does not depend on the selection."""
    s, params = _member_scene("tree", 64)

    def mean(x):
        params["lamps.m1.to_world"] = _member_pose(mi.Float(x))
        params.update()
        return float(np.array(mi.render(s, params, seed=1, seed_grad=2)).mean())
    fd = (mean(0.31) - mean(0.29)) / 0.02
    s, params = _member_scene(selection, spp)
    x = mi.Float(0.3)
    dr.enable_grad(x)
    params["lamps.m1.to_world"] = _member_pose(x)
    params.update()
    dr.backward(dr.mean(mi.render(s, params, seed=1, seed_grad=2), axis=None))
    assert abs(fd) > 0.1
    assert float(dr.grad(x)[0]) == pytest.approx(fd, rel=0.02)
