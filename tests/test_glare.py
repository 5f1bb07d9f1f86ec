"""Glare: luminous openings (their projected area, their luminance to cameras), UGR by CIE 117's
formula and from a fisheye picture, and EN 13201-3's threshold increment, each against a float64
computation written here from the geometry and the published formulas."""

import csv
import json
import math
import warnings

import numpy as np
import pytest

import mitsuba as mi
import photometry
from conftest import T, real_path
from photometry.ies import format_ies
from photometry.opening import Opening, from_file, projected_area


# -- projected area: the formulas against the silhouette's convex hull ---------------------------

def hull_area(points):
    """Area of the convex hull of 2-D points (Andrew's monotone chain, shoelace)."""
    pts = sorted(map(tuple, np.round(points, 12)))

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out
    ring = np.array(half(pts)[:-1] + half(pts[::-1])[:-1])
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def surface_points(kind, w, l, h, n=720):
    """Points on the boundary of each opening, parametrised here (not from photometry.opening)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    a, b, c = w / 2, l / 2, h / 2
    if kind == "rectangle":
        return np.array([[sx * a, sy * b, 0] for sx in (-1, 1) for sy in (-1, 1)])
    if kind == "box":
        return np.array([[sx * a, sy * b, sz * c] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    if kind == "disk":
        return np.column_stack([a * np.cos(t), b * np.sin(t), 0 * t])
    if kind == "vertical_cylinder":
        return np.vstack([np.column_stack([a * np.cos(t), b * np.sin(t), z + 0 * t]) for z in (-c, c)])
    if kind == "horizontal_cylinder_x":
        return np.vstack([np.column_stack([x + 0 * t, b * np.cos(t), c * np.sin(t)]) for x in (-a, a)])
    if kind == "horizontal_cylinder_y":
        return np.vstack([np.column_stack([a * np.cos(t), y + 0 * t, c * np.sin(t)]) for y in (-b, b)])
    t = t[::3]
    u, v = np.meshgrid(np.linspace(0, np.pi, n // 6), t)
    return np.column_stack([(a * np.sin(u) * np.cos(v)).ravel(), (b * np.sin(u) * np.sin(v)).ravel(),
                            (c * np.cos(u)).ravel()])


@pytest.mark.parametrize("kind,size", [("rectangle", (0.6, 0.3, 0)), ("disk", (0.4, 0.25, 0)),
                                       ("box", (0.6, 0.3, 0.1)), ("vertical_cylinder", (0.4, 0.3, 0.2)),
                                       ("horizontal_cylinder_x", (1.2, 0.1, 0.08)),
                                       ("horizontal_cylinder_y", (0.1, 1.2, 0.08)), ("sphere", (0.2, 0.3, 0.4))])
def test_projected_area_is_the_silhouette_area(kind, size):
    rng = np.random.default_rng(7)
    d = rng.normal(size=(12, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    pts = surface_points(kind, *size)
    for direction, area in zip(d, projected_area(Opening(kind, *size), d, floor=False)):
        e1 = np.cross(direction, [0.3, 0.5, 0.8])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(direction, e1)
        ref = hull_area(np.column_stack([pts @ e1, pts @ e2]))
        assert area == pytest.approx(ref, rel=2e-4 if kind != "sphere" else 2e-3)


def test_openings_as_files_state_them():
    rect = from_file(photometry.load(real_path("luxcore__ASA_15M_R2.ies")).luminous_opening)
    assert (rect.kind, rect.source) == ("rectangle", "file") and rect.width == pytest.approx(0.377952)
    disk = from_file(photometry.load(real_path("lighting-R__ldt_min_example.ldt")).luminous_opening)
    assert disk.kind == "disk" and disk.width == disk.length == pytest.approx(0.45)
    tube = from_file(photometry.load(real_path("eulumdat-rs__road_luminaire.ldt")).luminous_opening)
    assert tube.kind == "vertical_cylinder" and tube.height == pytest.approx(0.14)
    with pytest.warns(photometry.PhotometryWarning, match="sphere of 0.1 m"):
        none = from_file(photometry.LuminousOpening("point", 0.0, 0.0, 0.0), "x.ies")
    assert (none.kind, none.width, none.source) == ("sphere", 0.1, "default")
    with pytest.warns(photometry.PhotometryWarning, match="round opening of diameter 0.12"):
        round_ = from_file(photometry.LuminousOpening("unknown", 0.12, 0.0, 0.0), "y.ies")
    assert round_.kind == "disk" and round_.length == 0.12


def test_an_opening_given_in_the_scene(rgb):
    em = mi.load_dict({"type": "photometric_point", "opening": "vertical_cylinder", "opening_width": 0.2,
                       "opening_height": 0.3})
    assert em.opening == Opening("vertical_cylinder", 0.2, 0.2, 0.3)
    assert mi.load_dict({"type": "photometric_point"}).opening is None        # no file, none given
    with pytest.raises(Exception, match="photometric_point: parameter 'opening'.*height"):
        mi.load_dict({"type": "photometric_point", "opening": "box", "opening_width": 0.2, "opening_length": 0.2})
    with pytest.raises(Exception, match="parameter 'opening' must be one of"):
        mi.load_dict({"type": "photometric_point", "opening": "triangle"})


# -- opening luminance seen by a camera ------------------------------------------------------------

OPENING_FILES = {"rectangle": "luxcore__ASA_15M_R2.ies", "disk": "lighting-R__ldt_min_example.ldt",
                 "vertical_cylinder": "eulumdat-rs__road_luminaire.ldt"}
VIEWS = [(0.0, 0.0), (20.0, 30.0), (40.0, 100.0), (60.0, 200.0), (75.0, 300.0)]       # (γ, C) in degrees


def closed_form_area(kind, w, l, h, gamma):
    g = math.radians(gamma)
    if kind == "rectangle":
        return w * l * math.cos(g)
    if kind == "disk":
        return math.pi * w * l / 4 * math.cos(g)
    return math.pi * w * w / 4 * math.cos(g) + w * h * math.sin(g)          # round vertical cylinder


def test_opening_luminance_is_intensity_over_projected_area(rgb):
    """Three real files' openings (rectangle, disk, cylinder) seen from five directions each by
    camera rays under photometric_openings: Y within 1 % of I(ω) / A_proj(ω), I the luminaire's
    own intensity toward the camera (eval_direction · d²) and A_proj computed here."""
    import drjit as dr
    yaw = 25.0
    spots = {kind: np.array([4.0 * i, 0.0, 3.0]) for i, kind in enumerate(OPENING_FILES)}
    scene_dict = {"type": "scene"}
    for kind, name in OPENING_FILES.items():
        scene_dict[kind] = {"type": "photometric_point", "filename": real_path(name),
                            "to_world": T().translate(spots[kind].tolist()) @ T().rotate([0, 0, 1], yaw)
                            @ T().rotate([1, 0, 0], 180)}
    scene = mi.load_dict(scene_dict)
    frame = {kind: T().rotate([0, 0, 1], yaw) @ T().rotate([1, 0, 0], 180) for kind in OPENING_FILES}
    origins, eyes, directions, expect = [], [], [], []
    for kind in OPENING_FILES:
        for gamma, c in VIEWS:
            g, cc = math.radians(gamma), math.radians(c)
            local = np.array([math.sin(g) * math.cos(cc), -math.sin(g) * math.sin(cc), math.cos(g)])  # C=90 at -Y
            world = np.array(frame[kind] @ mi.ScalarVector3f(*local))
            aim = np.array(frame[kind] @ mi.ScalarVector3f(0.013, 0.007, 0.0))   # off the mesh's vertices
            origins.append(spots[kind] + aim + 2.5 * world)
            eyes.append(spots[kind] + 2.5 * world)            # the same direction ω from the luminaire
            directions.append(-world)
            expect.append(kind)
    o, d = np.array(origins), np.array(directions)
    ray = mi.RayDifferential3f(mi.Point3f(*o.T.astype(np.float32)), mi.Vector3f(*d.T.astype(np.float32)))
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(0, len(o))
    integrator = mi.load_dict({"type": "photometric_openings", "nested": {"type": "path"}})
    value, valid, _ = integrator.sample(scene, sampler, ray, None, True)
    y = np.array(value.x * 0.2126 + value.y * 0.7152 + value.z * 0.0722, dtype=np.float64)
    emitters = {em.id(): em for em in scene.emitters()}
    it = dr.zeros(mi.SurfaceInteraction3f, len(o))
    it.p = mi.Point3f(*np.array(eyes).T.astype(np.float32))
    for i, kind in enumerate(expect):
        em = emitters[kind]
        opening = em.opening
        ds = dr.zeros(mi.DirectionSample3f, len(o))
        e = em.eval_direction(it, ds, True)
        intensity = float(np.array(e.x * 0.2126 + e.y * 0.7152 + e.z * 0.0722)[i]) * 2.5 ** 2
        area = closed_form_area(kind, opening.width, opening.length, opening.height, VIEWS[i % 5][0])
        assert y[i] == pytest.approx(intensity / area, rel=0.01), (kind, VIEWS[i % 5])


def test_an_array_member_shows_its_opening_as_a_separate_luminaire_does(rgb):
    """The same luminaire seen through the same camera ray, once separate and once a member of a
    photometric_array: the same opening luminance, and a glare table row."""
    import drjit as dr
    from emitters.tools import glare
    lum = {"type": "photometric_point", "filename": real_path("luxcore__ASA_15M_R2.ies"),
           "to_world": T().translate([0, 0, 2]) @ T().rotate([1, 0, 0], 180)}
    values = []
    for scene in (mi.load_dict({"type": "scene", "lum": lum}),
                  mi.load_dict({"type": "scene", "row": {"type": "photometric_array", "a": lum}})):
        ray = mi.RayDifferential3f(mi.Point3f(0.3, 0.1, 0.0), dr.normalize(mi.Vector3f(-0.3, -0.1, 2.0)))
        sampler = mi.load_dict({"type": "independent"})
        sampler.seed(0, 1)
        value, _, _ = mi.load_dict({"type": "photometric_openings"}).sample(scene, sampler, ray, None, True)
        values.append(float(value.y[0]))
        assert [r["seen"] for r in glare.luminaire_table(mi, dr, scene, (0.3, 0.1, 0.0), (0, 0, 1), (0, 1, 0))] == [True]
    assert values[0] > 1000 and values[1] == pytest.approx(values[0], rel=1e-5)


def test_openings_light_nothing(rgb):
    """With the openings shown, every pixel that does not see one is the nested integrator's,
    sample for sample: the openings change no lighting."""
    scene = mi.load_dict({
        "type": "scene",
        "floor": {"type": "rectangle", "to_world": T().scale(3)},
        "lum": {"type": "photometric_point", "filename": real_path("luxcore__ASA_15M_R2.ies"),
                "to_world": T().translate([0, 0, 2]) @ T().rotate([1, 0, 0], 180)},
        "sensor": {"type": "perspective", "fov": 60,
                   "to_world": T().look_at(origin=[0, -3, 1.2], target=[0, 0, 1.4], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 32, "height": 32, "rfilter": {"type": "box"}}}})
    plain = np.array(mi.render(scene, integrator=mi.load_dict({"type": "path"}), spp=4, seed=3))
    shown = np.array(mi.render(scene, integrator=mi.load_dict({"type": "photometric_openings", "n": {"type": "path"}}),
                               spp=4, seed=3))
    changed = np.any(shown != plain, axis=2)
    assert 2 <= changed.sum() <= 200                        # the opening, a few dozen pixels
    assert shown[changed].mean() > 50 * plain[~changed].mean()


@pytest.mark.parametrize("variant", ["llvm_ad_rgb", "llvm_ad_spectral"])
def test_openings_over_a_light_tracer(variant):
    """Under ptracer the openings are composited over its image: every pixel that sees none is
    ptracer's own image (to its float summation order), every pixel the opening covers wholly is
    the luminance path tracing's openings show (the same camera samples). Wholly covered: path
    tracing with the openings gives the same value with the room (a floor, and a ceiling behind
    the opening, lit by the floor) and without it."""
    mi.set_variant(variant)
    import emitters
    emitters.register()
    lamp = {"type": "photometric_point", "filename": real_path("luxcore__ASA_15M_R2.ies"),
            "to_world": T().translate([0, 0, 2]) @ T().rotate([1, 0, 0], 180)}
    sensor = {"type": "perspective", "fov": 60,
              "to_world": T().look_at(origin=[0, -1.5, 1.2], target=[0, 0, 1.6], up=[0, 0, 1]),
              "film": {"type": "hdrfilm", "width": 24, "height": 24, "rfilter": {"type": "box"}}}
    floor = {"type": "rectangle", "to_world": T().scale(3)}
    ceiling = {"type": "rectangle", "to_world": T().translate([0, 0, 2.05]) @ T().rotate([1, 0, 0], 180) @ T().scale(3)}
    scene = mi.load_dict({"type": "scene", "floor": floor, "ceiling": ceiling, "lum": lamp, "sensor": sensor})

    def render(kind, shown, where=scene):
        nested = {"type": kind}
        integrator = {"type": "photometric_openings", "n": nested} if shown else nested
        return np.array(mi.render(where, integrator=mi.load_dict(integrator), spp=8, seed=3))
    light_traced, path, path_shown = render("ptracer", False), render("path", False), render("path", True)
    over = render("ptracer", True)
    opening = np.any(path_shown != path, axis=2)
    assert 1 <= opening.sum() <= 60
    assert light_traced[~opening].max() > 0                 # ptracer's floor and ceiling, around the opening
    np.testing.assert_allclose(over[~opening], light_traced[~opening], rtol=0, atol=1e-5 * light_traced.max())
    unlit = render("path", True, mi.load_dict({"type": "scene", "lum": lamp, "sensor": sensor}))
    full = opening & np.all(path_shown == unlit, axis=2)
    assert 1 <= full.sum() < opening.sum()                  # some pixels wholly covered, some at the edge
    np.testing.assert_allclose(over[full], path_shown[full], rtol=1e-5)
    assert over[opening].min() > 0.25 * path_shown[opening].min()


# -- UGR ---------------------------------------------------------------------------------------------

ROOM_I = lambda gamma: 400.0 * np.cos(gamma) + 150.0           # noqa: E731  (cd, γ ≤ 90°; 0 above)
ROOM_SIDE, ROOM_HEIGHT, ROOM_LUMINAIRES = 3.0, 2.8, [(-1.2, -0.6), (1.2, -0.6), (-1.2, 1.8), (1.2, 1.8)]
EYE, VIEW = np.array([0.3, -2.4, 1.2]), np.array([0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    """A 6 × 6 × 2.8 m room (ρ 0.5) with four luminaires of a rotationally symmetric file with a
    0.6 × 0.6 m opening, 5 cm below the ceiling."""
    mi.set_variant("llvm_ad_rgb")
    import emitters
    emitters.register()
    gamma = np.arange(0.0, 180.5, 1.0)
    cd = np.where(gamma <= 90.0, ROOM_I(np.radians(gamma)), 0.0)
    path = tmp_path_factory.mktemp("room") / "panel.ies"
    path.write_text(format_ies(gamma, [0.0], [cd], opening_m=(0.6, 0.6, 0.0)))
    s = ROOM_SIDE
    walls = {f"wall{i}": {"type": "rectangle", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.5}},
                          "to_world": t} for i, t in enumerate([
                              T().scale([s, s, 1]),
                              T().translate([0, 0, ROOM_HEIGHT]) @ T().rotate([1, 0, 0], 180) @ T().scale([s, s, 1]),
                              T().translate([0, s, 1.4]) @ T().rotate([1, 0, 0], 90) @ T().scale([s, 1.4, 1]),
                              T().translate([0, -s, 1.4]) @ T().rotate([1, 0, 0], -90) @ T().scale([s, 1.4, 1]),
                              T().translate([s, 0, 1.4]) @ T().rotate([0, 1, 0], -90) @ T().scale([1.4, s, 1]),
                              T().translate([-s, 0, 1.4]) @ T().rotate([0, 1, 0], 90) @ T().scale([1.4, s, 1])])}
    lums = {f"lum{i}": {"type": "photometric_point", "filename": str(path),
                        "to_world": T().translate([x, y, ROOM_HEIGHT - 0.05]) @ T().rotate([1, 0, 0], 180)}
            for i, (x, y) in enumerate(ROOM_LUMINAIRES)}
    return mi.load_dict({"type": "scene", **walls, **lums})


def hand_ugr(background):
    """CIE 117 by hand for the room: L = I(γ) / (A cos γ), ω = A cos γ / R², Guth's p from the
    source's height H above the eye, its lateral offset T and its distance along the line of
    sight (τ = atan(T/H), σ = acos(along/R))."""
    total = 0.0
    for x, y in ROOM_LUMINAIRES:
        along, lateral, height = y - EYE[1], abs(x - EYE[0]), ROOM_HEIGHT - 0.05 - EYE[2]
        r = math.sqrt(along ** 2 + lateral ** 2 + height ** 2)
        if along <= 0:
            continue
        cos_gamma = height / r
        area = 0.36 * cos_gamma
        lum = ROOM_I(math.acos(cos_gamma)) / area
        omega = area / r ** 2
        sigma = math.degrees(math.acos(along / r))
        tau = math.degrees(math.atan2(lateral, height))
        ln_p = (35.2 - 0.31889 * tau - 1.22 * math.exp(-2 * tau / 9)) * 1e-3 * sigma \
            + (21 + 0.26667 * tau - 0.002963 * tau ** 2) * 1e-5 * sigma ** 2
        total += lum ** 2 * omega / math.exp(ln_p) ** 2
    return 8 * math.log10(0.25 / background * total)


def test_ugr_formula_matches_a_hand_computation(room):
    import drjit as dr
    from emitters.tools import glare
    table = glare.luminaire_table(mi, dr, room, EYE, VIEW)
    assert sum(r["seen"] for r in table) == 4
    for background in (20.0, 60.0):
        assert glare.ugr_by_formula(table, background) == pytest.approx(hand_ugr(background), abs=0.1)


def test_picture_ugr_matches_the_formula(room):
    """The fisheye picture's glare sources and background give the formula's UGR within ±1 (and its
    L_b within 10 %)."""
    import drjit as dr
    from emitters.tools import glare
    background, _ = glare.background_luminance(mi, dr, room, EYE, VIEW, precision=0.03)
    formula = glare.ugr_by_formula(glare.luminaire_table(mi, dr, room, EYE, VIEW), background)
    picture = glare.evaluate_picture(glare.fisheye_luminance(mi, room, EYE, VIEW, size=160, spp=16))
    assert len(picture["sources"]) >= 4
    assert picture["background"] == pytest.approx(background, rel=0.1)
    assert picture["ugr"] == pytest.approx(formula, abs=1.0)


def guth(sigma_deg, tau_deg):
    return math.exp((35.2 - 0.31889 * tau_deg - 1.22 * math.exp(-2 * tau_deg / 9)) * 1e-3 * sigma_deg
                    + (21 + 0.26667 * tau_deg - 0.002963 * tau_deg ** 2) * 1e-5 * sigma_deg ** 2)


def test_surface_luminaires_are_counted_by_the_formula(room):
    """A photometric rectangle and disk (the panel file of the room), two panels of a
    photometric_panels mesh, a Lambertian tube, and a rectangle hidden behind a box: each row's L,
    ω and p against I(γ)/(A cos γ) (the tube: its radiance), A cos γ/R² (the tube: 2Rℓ sin ψ/R²)
    and Guth's index from the geometry, written here; the hidden one is not counted; the UGR of the
    rows within ±0.1 of the sum written here."""
    import drjit as dr
    from emitters.panels import panels_mesh
    from emitters.tools import glare
    panel_file = next(em for em in room.emitters() if em.id() == "lum0").filename
    down = T().rotate([1, 0, 0], 180)
    flat = {"rect": ((0.4, 1.5), 0.36, "rectangle", [0.3, 0.3, 1]), "disk": ((-1.0, 2.5), math.pi * 0.2 ** 2, "disk",
                                                                              [0.2, 0.2, 1])}
    scene = {"type": "scene", "floor": {"type": "rectangle", "to_world": T().scale(6)},
             "box": {"type": "cube", "to_world": T().translate([1.66, 1.12, 2.4]) @ T().scale(0.2)},
             "hidden": {"type": "rectangle", "to_world": T().translate([2.0, 2.0, 2.8]) @ down @ T().scale(0.2),
                        "emitter": {"type": "photometric_area", "filename": panel_file}},
             "tube": {"type": "cylinder", "p0": [1.5, 3.0, 2.6], "p1": [1.5, 4.2, 2.6], "radius": 0.05,
                      "emitter": {"type": "photometric_cylinder", "radiance": 3000.0}},
             "panels": panels_mesh(mi, [np.array((T().translate([x, y, 2.8]) @ down @ T().scale(0.3)).matrix)
                                        for x, y in ((-1.5, 1.0), (-0.5, 4.0))],
                                   {"type": "photometric_panels", "filename": panel_file})}
    for name, ((x, y), _, shape, scale) in flat.items():
        scene[name] = {"type": shape, "to_world": T().translate([x, y, 2.8]) @ down @ T().scale(scale),
                       "emitter": {"type": "photometric_area", "filename": panel_file}}
    scene = mi.load_dict(scene)
    rows = glare.luminaire_table(mi, dr, scene, EYE, VIEW)
    assert len(rows) == 6 and sum(r["seen"] for r in rows) == 5
    assert not next(r for r in rows if np.allclose(r["position"], [2.0, 2.0, 2.8]))["seen"]
    assert {r["id"] for r in rows} == {"rect", "disk", "tube", "hidden", "panels[0]", "panels[1]"}
    sources = [((0.4, 1.5, 2.8), 0.36, None), ((-1.0, 2.5, 2.8), math.pi * 0.04, None), ((-1.5, 1.0, 2.8), 0.36, None),
               ((-0.5, 4.0, 2.8), 0.36, None), ((1.5, 3.6, 2.6), None, 3000.0)]
    total = 0.0
    for centre, area, radiance in sources:
        d = np.array(centre) - EYE
        r = float(np.linalg.norm(d))
        if radiance is None:
            cos_gamma = d[2] / r                                       # nadir down: γ from −z toward the eye
            lum, a_proj = ROOM_I(math.acos(cos_gamma)) / (area * cos_gamma), area * cos_gamma
        else:
            sin_psi = math.sqrt(1 - (d[1] / r) ** 2)                  # the tube runs along y
            lum, a_proj = radiance, 2 * 0.05 * 1.2 * sin_psi
        sigma = math.degrees(math.acos(d[1] / r))
        tau = math.degrees(math.atan2(abs(d[0]), d[2]))
        p = guth(sigma, tau)
        row = next(row for row in rows if np.allclose(row["position"], centre, atol=1e-5))
        assert row["seen"]
        assert row["luminance"] == pytest.approx(lum, rel=0.01)
        assert row["solid_angle"] == pytest.approx(a_proj / r ** 2, rel=1e-4)
        assert row["p"] == pytest.approx(p, rel=1e-6)
        total += lum ** 2 * (a_proj / r ** 2) / p ** 2
    assert glare.ugr_by_formula(rows, 20.0) == pytest.approx(8 * math.log10(0.25 / 20.0 * total), abs=0.1)


# -- threshold increment ------------------------------------------------------------------------------

LANTERN_I = lambda gamma: 300.0 + 500.0 * np.sin(gamma) ** 2     # noqa: E731  (cd, γ ≤ 90°)


def test_threshold_increment_matches_a_hand_computation(tmp_path, rgb):
    """Three lanterns 8 m high, 30 m apart, 1 m in from the kerb; the EN 13201-3 observer 1.5 m high,
    60 m before the first, looking 1° down the road: TI within 1 % of float64 by hand."""
    import drjit as dr
    from emitters.tools import glare
    gamma = np.arange(0.0, 180.5, 1.0)
    path = tmp_path / "lantern.ies"
    path.write_text(format_ies(gamma, [0.0], [np.where(gamma <= 90.0, LANTERN_I(np.radians(gamma)), 0.0)]))
    lanterns = [np.array([60.0 + 30.0 * k, 1.0, 8.0]) for k in range(3)]
    scene = mi.load_dict({"type": "scene", **{f"l{k}": {"type": "photometric_point", "filename": str(path),
                                                        "to_world": T().translate(p.tolist()) @ T().rotate([1, 0, 0], 180)}
                                                  for k, p in enumerate(lanterns)}})
    eye = np.array([0.0, 2.75, 1.5])
    view = np.array([math.cos(math.radians(1)), 0.0, -math.sin(math.radians(1))])
    veiling = 0.0
    for p in lanterns:
        offset = p - eye
        d = np.linalg.norm(offset)
        theta = math.degrees(math.acos(offset @ view / d))
        e = LANTERN_I(math.acos((p[2] - eye[2]) / d)) * math.cos(math.radians(theta)) / d ** 2
        veiling += 9.86 * (1 + (23 / 66.4) ** 4) * e / theta ** 2
    l_av = 1.2
    ti, lv, rows = glare.threshold_increment(mi, dr, scene, eye, view, l_av)
    assert all(r["counts"] for r in rows)
    assert lv == pytest.approx(veiling, rel=0.01)
    assert ti == pytest.approx(65 * veiling / l_av ** 0.8, rel=0.01)
    assert glare.threshold_increment(mi, dr, scene, eye, view, 8.0)[0] == pytest.approx(
        95 * veiling / 8.0 ** 1.05, rel=0.01)


# -- the fisheye camera ------------------------------------------------------------------------------

@pytest.mark.parametrize("projection", ["equisolid", "equidistant"])
def test_fisheye_rays_and_pixel_solid_angles(projection, rgb):
    from emitters.fisheye import pixel_directions
    d, omega, inside = pixel_directions(200, 200, projection)
    assert omega.sum() == pytest.approx(2 * math.pi, rel=0.01)
    sensor = mi.load_dict({"type": "photometric_fisheye", "projection": projection,
                           "to_world": T().look_at(origin=[0, 0, 0], target=[0, 1, 0], up=[0, 0, 1]),
                           "film": {"type": "hdrfilm", "width": 200, "height": 200}})
    rows, cols = np.nonzero(inside)
    pick = np.linspace(0, len(rows) - 1, 400).astype(int)
    u, v = (cols[pick] + 0.5) / 200, (rows[pick] + 0.5) / 200
    ray, weight = sensor.sample_ray(0.0, 0.5, mi.Point2f(u.astype(np.float32), v.astype(np.float32)), mi.Point2f(0.5))
    got = np.array([ray.d.x, ray.d.y, ray.d.z]).T
    local = d[rows[pick], cols[pick]]
    # camera frame (+Z forward, +Y up, +X left) to the world of this look_at: forward +y, up +z, left -x
    want = np.column_stack([-local[:, 0], local[:, 2], local[:, 1]])
    np.testing.assert_allclose(got, want, atol=2e-4)


def room_xml(folder):
    """The room as a scene file (the CLI's input): the panel file beside it."""
    gamma = np.arange(0.0, 180.5, 1.0)
    cd = np.where(gamma <= 90.0, ROOM_I(np.radians(gamma)), 0.0)
    (folder / "panel.ies").write_text(format_ies(gamma, [0.0], [cd], opening_m=(0.6, 0.6, 0.0)))
    s, half = ROOM_SIDE, ROOM_HEIGHT / 2
    walls = ['<scale x="{0}" y="{0}"/>', '<scale x="{0}" y="{0}"/><rotate x="1" angle="180"/><translate z="{2}"/>',
             '<scale x="{0}" y="{1}"/><rotate x="1" angle="90"/><translate y="{0}" z="{1}"/>',
             '<scale x="{0}" y="{1}"/><rotate x="1" angle="-90"/><translate y="-{0}" z="{1}"/>',
             '<scale x="{1}" y="{0}"/><rotate y="1" angle="-90"/><translate x="{0}" z="{1}"/>',
             '<scale x="{1}" y="{0}"/><rotate y="1" angle="90"/><translate x="-{0}" z="{1}"/>']
    shapes = [f'<shape type="rectangle"><bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>'
              f'<transform name="to_world">{w.format(s, half, ROOM_HEIGHT)}</transform></shape>' for w in walls]
    lums = [f'<emitter type="photometric_point" id="lum{i}"><string name="filename" value="panel.ies"/>'
            f'<transform name="to_world"><rotate x="1" angle="180"/><translate x="{x}" y="{y}" '
            f'z="{ROOM_HEIGHT - 0.05}"/></transform></emitter>' for i, (x, y) in enumerate(ROOM_LUMINAIRES)]
    path = folder / "room.xml"
    path.write_text('<scene version="3.0.0">' + "".join(shapes + lums) + "</scene>")
    return path


def test_a_design_under_a_glare_limit_meets_it_in_an_independent_glare_run(tmp_path, room):
    """photometric design --max-ugr: the designed room meets Ē and the UGR limit in photometric glare
    run on the written scene (the limit binds: the room dimmed evenly to 80 lx has UGR 16.5); an
    unreachable limit exits with status 3 and writes the best compromise."""
    from emitters.tools.cli import main
    xml = room_xml(tmp_path)
    eye, view = ",".join(map(str, EYE)), ",".join(map(str, VIEW))
    common = ["design", str(xml), "--extent=-2.5,2.5,-2.5,2.5", "--grid", "6x6", "--target-mean", "80",
              "--min-uniformity", "0.3", "--iterations", "40", "--observer", eye, "--view", view]
    assert main(common + ["--max-ugr", "16.3", "-o", str(tmp_path / "met")]) == 0
    report = json.loads((tmp_path / "met" / "report.json").read_text())["results"]["gradient"]
    assert report["independent_check"]["met"] and report["glare"]["independent_check"]["met"]
    # the limit shaped the design: the pair nearer the line of sight (the larger L²ω/p²) dimmed more
    rows = {r["luminaire"]: float(r["dimming"]) for r in csv.DictReader(open(tmp_path / "met" / "parameters.csv"))}
    assert max(rows["lum2"], rows["lum3"]) < 0.7 * min(rows["lum0"], rows["lum1"])
    assert main(["glare", str(tmp_path / "met" / "room_designed.xml"), "--observer", eye, "--view", view,
                 "--size", "32", "--spp", "2", "-o", str(tmp_path / "glare")]) == 0
    observed = json.loads((tmp_path / "glare" / "glare.json").read_text())["observers"][0]
    assert observed["ugr"] <= 16.3
    assert main(common + ["--max-ugr", "6", "--iterations", "6", "-o", str(tmp_path / "unmet")]) == 3
    assert (tmp_path / "unmet" / "room_designed.xml").exists()


def test_a_designs_glare_counts_the_luminaires_it_does_not_vary(tmp_path, room):
    """A surface luminaire beside the designed point luminaires: its L² ω / p² is part of the
    UGR the design holds to its limit (as photometric glare counts it), at every dimming."""
    import drjit as dr
    from emitters.tools import design, glare
    xml = room_xml(tmp_path)
    text = xml.read_text().replace("</scene>", (
        '<shape type="rectangle"><transform name="to_world"><scale value="0.3"/><rotate x="1" angle="180"/>'
        '<translate x="0.3" y="1.5" z="2.75"/></transform><emitter type="photometric_area" id="panel">'
        '<string name="filename" value="panel.ies"/></emitter></shape></scene>'))
    xml.write_text(text)
    scene = mi.load_file(str(xml))
    limit = design.GlareLimit(19.0, [(EYE, VIEW)], rays=4096)
    problem = design.Problem(mi, dr, scene, np.array([[0.0, 0.0, 0.8]]), glare=limit)
    rows = glare.luminaire_table(mi, dr, scene, EYE, VIEW)
    assert {r["id"] for r in rows if r["seen"]} == {"lum0", "lum1", "lum2", "lum3", "panel"}
    # each seen luminaire's L² ω / p² from the table's luminance, solid angle and Guth index (each
    # checked against closed forms above), not from the share the design reads
    term = {r["id"]: r["luminance"] ** 2 * r["solid_angle"] / r["p"] ** 2 for r in rows if r["seen"]}
    for dimming in (np.ones(4), np.array([1.0, 0.5, 0.25, 0.8])):
        background = problem._backgrounds(dimming)[0][0]
        total = sum(t * (dimming[int(k[3:])] ** 2 if k.startswith("lum") else 1.0) for k, t in term.items())
        ugr = problem.glare_values(dimming)[0]
        assert ugr == pytest.approx(8 * math.log10(0.25 * total / background), abs=1e-6)
        # the panel's term is counted: without it the UGR would be this much lower
        assert ugr - 8 * math.log10(0.25 * (total - term["panel"]) / background) > 1e-2


def test_glare_command(tmp_path, room):
    """``photometric glare`` on a scene file: the table, the picture, glare.json; bad input exits 2."""
    from emitters.tools.cli import main
    xml = tmp_path / "room.xml"
    xml.write_text(
        '<scene version="3.0.0"><shape type="rectangle"><transform name="to_world"><scale value="3"/></transform>'
        '</shape><emitter type="photometric_point"><string name="filename" value="'
        + real_path("luxcore__ASA_15M_R2.ies") + '"/><transform name="to_world"><rotate x="1" angle="180"/>'
        '<translate z="2.7"/></transform></emitter></scene>')
    out = tmp_path / "glare"
    assert main([ "glare", str(xml), "--observer=0,-2,1.2", "--view", "0,1,0", "--size", "48", "--spp", "4",
                 "-o", str(out)]) == 0
    report = json.loads((out / "glare.json").read_text())
    assert len(report["observers"]) == 1 and report["observers"][0]["luminaires"][0]["seen"]
    assert (out / "observer_0.png").stat().st_size > 1000
    assert main(["glare", str(xml), "--observer", "0,1", "--view", "0,1,0"]) == 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["glare", str(xml), "--observer=0,-2,1.2", "--observer=1,-2,1.2", "--view", "0,1,0",
                     "--view", "1,0,0", "--view", "0,0,1"]) == 2
