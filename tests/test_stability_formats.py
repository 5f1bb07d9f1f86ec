"""Stability of the readers: fuzzed IES and EULUMDAT input (mutated real and bundled files,
truncations at every position, random bytes, hostile numbers) gives a correct model or a
PhotometryError naming the file (and, for content errors, the line); never another
exception, a hang or a huge allocation."""

import math
import os
from pathlib import Path
import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import photometry
from photometry import PhotometryError, read_ies, read_ldt
from photometry.ies import format_ies
from conftest import REAL, SCENES

BUNDLED = os.path.join(SCENES, "luminaires", "spot.ies")
SMALL_LDT = os.path.join(REAL, "eulumdat-luminance__sample_05.ldt")
FUZZ = settings(max_examples=150, deadline=2000, suppress_health_check=[HealthCheck.too_slow])


def read(name, data):
    """Parse bytes as the format of `name`; assert the outcome is a sane model or a clear error."""
    reader = read_ldt if name.endswith(".ldt") else read_ies
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = reader(name, data)
    except PhotometryError as e:
        assert str(e).startswith(name), str(e)          # the message names the file
        return e
    candela = np.asarray(model.candela)
    assert np.all(np.isfinite(candela)) and np.all(candela >= 0)
    assert np.all(np.diff(model.theta_deg) > 0) and np.all(np.diff(model.phi_deg) >= 0)
    assert candela.size <= 4_000_000
    assert math.isfinite(model.flux())
    return model


def base_ies():
    return Path(BUNDLED).read_bytes()


def test_truncated_at_every_position():
    data = format_ies([0, 30, 60, 90], [0, 90, 180], np.full((3, 4), 100.0)).encode()
    outcomes = [read("t.ies", data[:k]) for k in range(len(data) + 1)]
    errors = [o for o in outcomes if isinstance(o, PhotometryError)]
    assert len(errors) >= len(data) - 12             # only a whole file (up to trailing blanks/digits) parses
    assert all(e.line is not None or "empty" in str(e) or "version" in str(e).lower() or "TILT" in str(e)
               for e in errors)


@FUZZ
@given(st.binary(max_size=600))
def test_random_bytes(data):
    read("random.ies", data)
    read("random.ldt", data)


TOKEN = re.compile(rb"[-+0-9.eE]+")


@FUZZ
@given(st.data())
def test_mutated_numbers(data):
    raw = base_ies()
    spans = [m.span() for m in TOKEN.finditer(raw)]
    picks = data.draw(st.lists(st.integers(0, len(spans) - 1), min_size=1, max_size=4))
    hostile = st.sampled_from([b"nan", b"NaN", b"inf", b"-inf", b"1e308", b"-1e308", b"1e39", b"0", b"-1",
                               b"99999999999", b"-0", b"1e-320", b"x", b"", b"3.5.2", b"--1"])
    out = bytearray(raw)
    for i in sorted(set(picks), reverse=True):
        a, b = spans[i]
        out[a:b] = data.draw(hostile)
    read("mutated.ies", bytes(out))


@pytest.mark.skipif(not os.path.exists(SMALL_LDT), reason="real corpus absent")
@FUZZ
@given(st.data())
def test_mutated_ldt_lines(data):
    lines = Path(SMALL_LDT).read_bytes().split(b"\n")
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(lines) - 1))
        lines[i] = data.draw(st.sampled_from([b"nan", b"inf", b"1e308", b"-5", b"0", b"", b"abc", b"99999999",
                                              lines[i] + b" junk"]))
    read("mutated.ldt", b"\n".join(lines))


def test_huge_counts_are_refused_before_allocating():
    cases = ((10 ** 9, 1, "expected number of vertical angles <= 4000000, found 1000000000"),
             (5000, 5000, "5000 x 5000 candela values is more than any real file holds (4000000)"),
             (3, 2 ** 31, "expected number of horizontal angles <= 4000000, found 2147483648"))
    for n_v, n_h, message in cases:
        text = f"IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 {n_v} {n_h} 1 2 0 0 0\n1 1 0\n0 90\n0\n1 1\n"
        e = read("huge.ies", text.encode())
        assert isinstance(e, PhotometryError) and e.line == 3 and message in str(e)


@pytest.mark.parametrize("bad,message", [
    ("nan", "expected candela value (2 of 3) (a finite number), found 'nan'"),
    ("inf", "expected candela value (2 of 3) (a finite number), found 'inf'"),
    ("-inf", "expected candela value (2 of 3) (a finite number), found '-inf'"),
    ("1e308", "candela value 1e+308 (after the file's factors) is not finite or beyond any real luminaire (1e+15 cd)"),
    ("2e15", "candela value 2e+15 (after the file's factors) is not finite or beyond any real luminaire (1e+15 cd)")])
def test_non_finite_and_huge_candela(bad, message):
    text = f"IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 0\n0 45 90\n0\n100 {bad} 50\n"
    out = read("v.ies", text.encode())
    assert isinstance(out, PhotometryError) and out.line == 7 and message in str(out)


def test_a_multiplier_that_overflows_is_refused():
    text = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1e300 3 1 1 2 0 0 0\n1 1 0\n0 45 90\n0\n100 100 50\n"
    out = read("m.ies", text.encode())
    assert isinstance(out, PhotometryError) and "candela value 1e+302" in str(out)


def test_duplicate_unsorted_single_and_zero():
    dup = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 0\n0 45 45\n0\n1 2 3\n"
    e = read("dup.ies", dup.encode())
    assert isinstance(e, PhotometryError) and e.line == 5
    assert "vertical angles must be strictly ascending: duplicate value 45 after 45" in str(e)
    uns = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 0\n0 90 45\n0\n1 2 3\n"
    e = read("unsorted.ies", uns.encode())
    assert isinstance(e, PhotometryError) and e.line == 5 and "unsorted value 45 after 90" in str(e)
    single = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 1 1 1 2 0 0 0\n1 1 0\n0\n0\n100\n"
    e = read("single.ies", single.encode())
    assert isinstance(e, PhotometryError) and e.line == 5
    assert "expected at least 2 vertical angles to define a distribution" in str(e)
    zero = format_ies([0, 45, 90], [0], [[0.0, 0.0, 0.0]]).encode()
    model = read("zero.ies", zero)
    assert isinstance(model, photometry.Photometry) and model.flux() == 0.0


def test_missing_file_is_a_photometry_error(tmp_path):
    with pytest.raises(PhotometryError, match="cannot read file"):
        photometry.load(tmp_path / "absent.ies")
