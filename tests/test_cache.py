"""The persistent reconstruction cache: a hit is bit-identical to a fresh fit, keyed by the
file's content and the settings; a damaged entry is refitted with a warning, never used."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import photometry
from photometry import cache
from conftest import SCENES

HERE = os.path.dirname(os.path.abspath(__file__))
WALL = os.path.join(SCENES, "luminaires", "wallwasher.ies")
TROFFER = os.path.join(SCENES, "luminaires", "troffer.ies")
DIRS = np.random.default_rng(3).normal(size=(20_000, 3))
DIRS /= np.linalg.norm(DIRS, axis=1, keepdims=True)


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("PHOTOMETRY_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.mark.parametrize("name", ["wallwasher", "spot"])
@pytest.mark.parametrize("mode", ["baked", "kernel"])
def test_a_hit_is_bit_identical_to_a_fresh_fit(cache_dir, mode, name):
    path = os.path.join(SCENES, "luminaires", f"{name}.ies")
    _, fresh, hit = cache.reconstruct(path, mode=mode)
    assert not hit and len(list(cache_dir.iterdir())) == (2 if mode == "baked" else 1)   # (baked: its fit too)
    _, cached, hit = cache.reconstruct(path, mode=mode)
    assert hit
    assert np.array_equal(fresh.evaluate(DIRS), cached.evaluate(DIRS))
    for a, b in zip(getattr(fresh, "solid", fresh).levels, getattr(cached, "solid", cached).levels):
        assert np.array_equal(a.weight, b.weight) and np.array_equal(a.centres, b.centres)
    if mode == "baked":
        assert np.array_equal(fresh.table, cached.table) and np.array_equal(fresh.octahedral, cached.octahedral)
        assert (fresh.meridian is None) == (name == "wallwasher") and (
            cached.meridian is None if fresh.meridian is None else np.array_equal(fresh.meridian, cached.meridian))
    assert cached.flux() == fresh.flux()


def test_either_mode_is_made_from_the_other_modes_fit(cache_dir, monkeypatch):
    """The kernel fit is the costly part and the same for both modes: a baked solid after a
    kernel one (or a kernel one after a baked one) fits nothing, and equals a fresh one."""
    fits = []
    fit = photometry.Photometry.reconstruct
    monkeypatch.setattr(photometry.Photometry, "reconstruct", lambda self, **kw: fits.append(kw) or fit(self, **kw))
    _, kernel, _ = cache.reconstruct(TROFFER, mode="kernel")
    _, baked, hit = cache.reconstruct(TROFFER, mode="baked")
    assert not hit and len(fits) == 1 and fits[0]["mode"] == "kernel"
    fresh = fit(photometry.load(TROFFER), mode="baked")
    assert np.array_equal(baked.table, fresh.table) and np.array_equal(baked.octahedral, fresh.octahedral)
    monkeypatch.setenv("PHOTOMETRY_CACHE_DIR", str(cache_dir / "other"))
    cache.reconstruct(TROFFER, mode="baked", tolerance=0.01)
    assert cache.reconstruct(TROFFER, mode="kernel", tolerance=0.01)[2] and len(fits) == 2


def test_the_key_is_the_content_and_the_settings(cache_dir, tmp_path):
    raw = open(WALL, "rb").read()
    assert cache.key(raw, 0.0, {"tolerance": 0.008}) != cache.key(raw, 0.0, {"tolerance": 0.004})
    assert cache.key(raw, 0.0, {}) != cache.key(raw, 10.0, {})
    assert cache.key(raw, 0.0, {}) != cache.key(raw.replace(b"1575", b"1576"), 0.0, {})
    copy = tmp_path / "renamed.ies"
    copy.write_bytes(raw)
    cache.reconstruct(WALL, mode="kernel")
    assert cache.reconstruct(str(copy), mode="kernel")[2]          # same bytes, another name: a hit


@pytest.fixture(scope="module")
def good_entry(tmp_path_factory):
    """A kernel fit of the wall-washer and its cache entry (name, bytes), fitted once."""
    folder = tmp_path_factory.mktemp("good")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("PHOTOMETRY_CACHE_DIR", str(folder))
        _, fresh, _ = cache.reconstruct(WALL, mode="kernel")
    entry = next(folder.iterdir())
    return fresh, entry.name, entry.read_bytes()


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty"])
def test_a_damaged_entry_is_refitted_with_a_warning(cache_dir, good_entry, damage):
    fresh, name, data = good_entry
    cache_dir.mkdir()
    entry = cache_dir / name
    entry.write_bytes({"truncated": data[: len(data) // 2], "garbage": b"not an npz" * 10, "empty": b""}[damage])
    with pytest.warns(photometry.PhotometryWarning, match="damaged reconstruction cache entry"):
        _, solid, hit = cache.reconstruct(WALL, mode="kernel")
    assert not hit and np.array_equal(solid.evaluate(DIRS), fresh.evaluate(DIRS))
    assert cache.reconstruct(WALL, mode="kernel")[2]               # replaced by a good entry


def test_turned_off_it_writes_nothing(cache_dir, monkeypatch):
    monkeypatch.setenv("PHOTOMETRY_CACHE", "0")
    assert not cache.reconstruct(WALL, mode="kernel")[2]
    assert not cache_dir.exists()


def test_a_second_process_loads_every_solid_from_the_cache(tmp_path):
    """Parallel loading of a point, an area and a tube luminaire of 3 files twice: the first
    process fits each file once, the second fits none and renders the same images."""
    runs = []
    for _ in range(2):
        run = subprocess.run([sys.executable, os.path.join(HERE, "_loading.py"), "--n", "3", "--files", "3",
                              "--kinds", "mixed", "--cache", str(tmp_path / "c")],
                             capture_output=True, text=True, timeout=300)
        assert run.returncode == 0, run.stderr[-2000:]
        runs.append(json.loads(run.stdout.strip().splitlines()[-1]))
    assert sorted(runs[0]["fits"].values()) == [1, 1, 1] and runs[0]["cache_hits"] == {}
    assert runs[1]["fits"] == {} and sorted(runs[1]["cache_hits"].values()) == [1, 1, 1]
    # The same image (a parallel render's sums may differ in their last bits between processes).
    assert runs[1]["mean"] == pytest.approx(runs[0]["mean"], rel=1e-6) and runs[0]["mean"] > 0
