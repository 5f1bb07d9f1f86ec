"""The reconstructed photometric solid: accuracy, flux, stability, symmetry, float32 precision."""

import math

import numpy as np
import pytest

import photometry  # first: it points Dr.Jit at a working LLVM
from photometry import sphere
from photometry.reconstruction import Domain, Level, _flux_coefficients
from photometry.solid import Solid
from conftest import fitted_solid, needs_real, real_files, real_path, solid_and_info
from _fits import dj, measured_directions


def solid_of(name):
    return fitted_solid(real_path(name))


@needs_real
@pytest.mark.parametrize("name", real_files())
def test_reproduces_measured_directions_and_flux(name):
    """float64 (numpy) and float32 (Dr.Jit, ``solid.info()``'s evaluation, which
    test_reconstruction_unseen checks further) within 1 % of peak at the measured directions."""
    s, info = solid_and_info(real_path(name))
    m = s.model
    d, ref = measured_directions(m)
    peak = m.max_candela
    assert info["finite_non_negative"]
    if peak == 0:
        assert np.all(s.evaluate(d) == 0) and info["max_error_measured"] == 0
        return
    assert np.max(np.abs(s.evaluate(d) - ref)) <= 0.01 * peak
    assert info["max_error_measured"] <= 0.01
    assert s.flux() == pytest.approx(m.flux(), rel=0.005)
    # That the clamped float32 solid, integrated numerically, carries the zonal flux is
    # test_reconstruction_unseen.test_real_file_meets_every_promise (solid.info()'s flux_error).
    assert s.nbytes < 410 * 1024


@needs_real
@pytest.mark.parametrize("name", ["luxcore__ASA_15M_R2.ies", "eulumdat-rs__ITALO_1_5P5_S05_3.140-3M.IES",
                                  "eulumdat-luminance__sample_01.ldt", "cu-calc__flood_2.2_typeB.ies"])
def test_poles_and_seam_have_no_spike(name):
    s = solid_of(name)
    m = s.model
    # A ring of directions 1e-5 rad around each pole, and both sides of the C = 0/360° seam.
    ring = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    for pole in (0.0, np.pi):
        theta = abs(pole - 1e-5)
        d = sphere.unit(np.full_like(ring, theta), ring) @ m.frame.T
        at_pole = s.evaluate((sphere.unit(np.array([pole]), np.array([0.0])) @ m.frame.T))[0]
        v = np.array(s.evaluate(dj(d)))
        assert np.all(np.isfinite(v))
        assert np.max(np.abs(v - at_pole)) <= 1e-3 * m.max_candela
    gamma = np.radians(np.linspace(1, 179, 89))
    for eps in (1e-6, 1e-4):
        a = np.array(s.evaluate(dj(sphere.unit(gamma, np.full_like(gamma, eps)) @ m.frame.T)))
        b = np.array(s.evaluate(dj(sphere.unit(gamma, np.full_like(gamma, 2 * np.pi - eps)) @ m.frame.T)))
        assert np.max(np.abs(a - b)) <= 1e-3 * m.max_candela


@needs_real
@pytest.mark.parametrize("name,mirrors", [
    ("luxcore__ASA_15M_R2.ies", [np.diag([1.0, -1.0, 1.0])]),                         # bilateral 0-180
    ("luxpy__Testlamp_Isym3_symmetryOverC90C270axis.ldt", [np.diag([-1.0, 1.0, 1.0])]),  # 90-270
    ("cu-calc__1.IES", [np.diag([1.0, -1.0, 1.0]), np.diag([-1.0, 1.0, 1.0])]),        # quadrant
    ("cu-calc__flood_2.1_typeB.IES", [np.diag([1.0, -1.0, 1.0])]),                    # Type B lateral (H -> -H)
])
def test_mirror_symmetric_input_gives_mirror_symmetric_output(name, mirrors):
    s = solid_of(name)
    d = sphere.fibonacci(20000).astype(np.float32)
    base = np.array(s.evaluate(dj(d)))
    for g in mirrors:
        np.testing.assert_array_equal(np.array(s.evaluate(dj(d @ g.astype(np.float32)))), base)


@needs_real
def test_rotational_input_gives_rotational_output():
    s = solid_of("eulumdat-luminance__sample_01.ldt")
    gamma = np.radians(np.linspace(0.5, 179.5, 180))
    base = np.array(s.evaluate(dj(sphere.unit(gamma, np.zeros_like(gamma)))))
    for c in np.radians([17.0, 90.0, 133.0, 251.0]):
        v = np.array(s.evaluate(dj(sphere.unit(gamma, np.full_like(gamma, c)))))
        np.testing.assert_allclose(v, base, rtol=2e-6, atol=1e-6 * base.max())


@needs_real
def test_type_b_flood_lateral_symmetry_in_file_angles():
    s = solid_of("cu-calc__flood_2.1_typeB.IES")
    m = s.model
    h, v = np.meshgrid(np.linspace(0, 89, 30), np.linspace(-89, 89, 40))
    left = m.canonical_to_local(*m.file_to_canonical(h, v)).reshape(-1, 3)
    right = m.canonical_to_local(*m.file_to_canonical(-h, v)).reshape(-1, 3)
    np.testing.assert_array_equal(np.array(s.evaluate(dj(left))), np.array(s.evaluate(dj(right))))


def _narrow_solid(omp):
    """A hand-made solid: 7 kernels with 1 − p = omp around the nadir, on float32 centres."""
    class M:
        symmetry, theta_deg, phi_deg, full_azimuth = "none", np.array([0.0, 180.0]), np.array([0.0, 360.0]), True
        frame = np.eye(3)
    alpha = 2 * math.asin(math.sqrt(omp / 2))
    ang = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    c = np.concatenate([[[0, 0, 1]], sphere.unit(np.full(6, 0.6 * alpha), ang)])
    c = c.astype(np.float32).astype(np.float64)
    dom = Domain(M)
    lv = Level(alpha, omp, c, np.array([1000.0, 300, 200, 500, 100, 50, 700]), _flux_coefficients(dom, c, alpha, omp))
    return Solid(M, dom, [lv], "lsq", 0.0, c, np.zeros(7)), alpha


@pytest.mark.parametrize("omp", [1e-2, 1e-4, 1e-6])
def test_float32_matches_float64_for_narrow_kernels(omp):
    s, alpha = _narrow_solid(omp)
    rng = np.random.default_rng(1)
    r = alpha * 1.2 * np.sqrt(rng.random(20000))
    d = sphere.unit(r, 2 * np.pi * rng.random(20000)).astype(np.float32)
    ref = s.evaluate(d.astype(np.float64))
    v = np.array(s.evaluate(dj(d)))
    big = ref > 0.02 * ref.max()
    assert big.sum() > 5000
    np.testing.assert_allclose(v[big], ref[big], rtol=1e-4)
    assert np.max(np.abs(v - ref)) <= 1e-4 * ref.max()
    # The kernel integrates to one (flux = Σ weights·(1 − p)·2π/3), however narrow.
    assert s.flux() == pytest.approx(2 * np.pi * omp / 3 * 2850.0, rel=1e-9)


def _grid_model(tmp_path, gamma, c, cd, name="g.ies"):
    from photometry.ies import format_ies
    path = tmp_path / name
    path.write_text(format_ies(gamma, c, cd))
    return photometry.load(path)


def test_all_zero_data_gives_zero_solid(tmp_path):
    with pytest.warns(photometry.PhotometryWarning):
        m = _grid_model(tmp_path, [0, 45, 90], [0], [[0, 0, 0]])
    s = m.reconstruct()
    assert s.flux() == 0.0 and s.levels == []
    d = sphere.fibonacci(100)
    assert np.all(s.evaluate(d) == 0) and np.all(np.array(s.evaluate(dj(d))) == 0)
    assert np.all(np.array(s.baked().evaluate(dj(d))) == 0)


def test_single_plane_data_and_isotropic(tmp_path):
    m = _grid_model(tmp_path, np.arange(0, 181, 10.0), [0], [np.full(19, 100.0)])
    s = m.reconstruct()
    v = np.array(s.evaluate(dj(sphere.fibonacci(5000))))
    np.testing.assert_allclose(v, 100.0, rtol=0.002)
    assert s.flux() == pytest.approx(400 * np.pi, rel=1e-6)


def test_isolated_spike_is_reproduced_without_nan(tmp_path):
    gamma = np.arange(0, 91, 5.0)
    cd = np.full((1, len(gamma)), 10.0)
    cd[0, 6] = 10000.0                 # one angle 1000x its neighbours
    m = _grid_model(tmp_path, gamma, [0], cd)
    s = m.reconstruct()
    d, ref = measured_directions(m)
    v = np.array(s.evaluate(dj(d)))
    assert np.all(np.isfinite(v)) and np.all(v >= 0)
    assert np.max(np.abs(v - ref)) <= 0.01 * 10000.0
    assert s.flux() == pytest.approx(m.flux(), rel=0.005)


def test_zero_outside_the_measured_range(tmp_path):
    m = _grid_model(tmp_path, np.arange(0, 91, 5.0), [0], [np.full(19, 50.0)])
    s = m.reconstruct()
    up = sphere.unit(np.radians(np.linspace(90.01, 180, 50)), np.zeros(50))
    assert np.all(np.array(s.evaluate(dj(up))) == 0)
    down = sphere.unit(np.radians(np.linspace(0, 89.9, 50)), np.zeros(50))
    np.testing.assert_allclose(np.array(s.evaluate(dj(down))), 50.0, rtol=0.01)


@needs_real
def test_published_method_and_both_delta_omegas():
    m = photometry.load(real_path("cu-calc__3.IES"))
    lsq = solid_of("cu-calc__3.IES")
    d, ref = measured_directions(m)
    err = {}
    for dw in ("lsq", "flux"):
        s = m.reconstruct(method="published", delta_omega=dw)
        assert len(s.levels) == 5 and s.levels[0].stats["alpha_deg"] == 90.0
        assert s.levels[-1].stats["alpha_deg"] == pytest.approx(5.625)
        err[dw] = np.max(np.abs(s.evaluate(d) - ref)) / m.max_candela
        if dw == "flux":   # each level keeps the measured flux
            assert s.flux() == pytest.approx(m.flux(), rel=1e-9)
    # Measured: published 0.69 % of peak, least squares 0.36 % (0.34 % before it kept the weak
    # kernels that hold dark zones' flux, issue 25).
    assert err["lsq"] > 1.5 * np.max(np.abs(lsq.evaluate(d) - ref)) / m.max_candela


@needs_real
def test_baked_mode_tracks_the_kernel_solid():
    m = photometry.load(real_path("eulumdat-rs__ITALO_1_5P5_S05_3.140-3M.IES"))
    s = solid_of("eulumdat-rs__ITALO_1_5P5_S05_3.140-3M.IES")
    b = m.reconstruct(mode="baked")
    assert b.mode == "baked" and b.n_theta >= 181
    d = sphere.fibonacci(50000)
    ref = s.evaluate(d)
    v = np.array(b.evaluate(dj(d)))
    np.testing.assert_allclose(v, b.evaluate(d.astype(np.float32).astype(np.float64)), atol=1e-4 * m.max_candela)
    assert np.max(np.abs(v - ref)) <= 0.02 * m.max_candela
    assert np.mean(np.abs(v - ref)) <= 1e-3 * m.max_candela


def test_a_rotational_solid_is_read_from_its_meridian_finer_than_the_octahedral_map():
    """A rotationally symmetric file bakes one meridian (uniform in sin γ/2) besides its tables:
    numpy and Dr.Jit read it alike, and it follows the kernel solid to 1e-4 of the peak where
    the octahedral map (363² nodes) errs by several times that; a file with C-planes has none."""
    from conftest import SCENES
    spot = photometry.load(f"{SCENES}/luminaires/spot.ies")
    b = spot.reconstruct(mode="baked", resolution=(181, 361))
    assert b.domain.rotational and b.meridian is not None and len(b.meridian) >= 8193
    assert photometry.load(f"{SCENES}/luminaires/troffer.ies").reconstruct(mode="baked").meridian is None
    rng = np.random.default_rng(11)
    g = np.concatenate([rng.uniform(0, math.pi, 40000), rng.uniform(0, 0.15, 10000)])   # and near the nadir
    c = rng.uniform(0, 2 * math.pi, len(g))
    d = np.stack([np.sin(g) * np.cos(c), np.sin(g) * np.sin(c), np.cos(g)], 1)
    u = d @ b.frame
    exact = np.where(b.domain.covered(u), np.maximum(b.solid.evaluate_canonical(u), 0.0), 0.0)
    peak = exact.max()
    meridian = b.evaluate(d)
    np.testing.assert_allclose(np.array(b.evaluate(dj(d))), b.evaluate(d.astype(np.float32).astype(np.float64)),
                               atol=2e-6 * peak)
    assert np.max(np.abs(meridian - exact)) <= 1e-4 * peak
    assert np.max(np.abs(b._evaluate_octahedral(u) - exact)) >= 4e-4 * peak
