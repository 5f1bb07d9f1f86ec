"""The README's examples run as written: the Python block renders a lit floor, the XML block
loads from scenes/ and its luminaire lights the floor."""

import os
import re

import numpy as np

import mitsuba as mi
from conftest import SCENES

README = os.path.join(os.path.dirname(__file__), "..", "README.md")


def blocks(language):
    with open(README, encoding="utf-8") as f:
        return re.findall(rf"```{language}\n(.*?)```", f.read(), re.S)


def test_python_example_renders_a_lit_floor_and_a_viewable_png(monkeypatch, tmp_path):
    monkeypatch.chdir(os.path.join(SCENES, ".."))
    code = blocks("python")
    example = next(c for c in code if "mi.load_dict" in c)
    assert '"out/floor.png"' in example
    example = example.replace("spp=16", "spp=2").replace('"type": "perspective",',
                                                         '"type": "perspective", "film": {"type": "hdrfilm", '
                                                         '"width": 24, "height": 16},')
    example = example.replace('"out/floor.png"', repr(str(tmp_path / "floor.png")))
    namespace = {}
    exec(compile(example, "README.md", "exec"), namespace)
    image = np.array(namespace["image"])
    assert image.shape == (16, 24, 3) and np.isfinite(image).all() and image.mean() > 0
    png = np.array(mi.Bitmap(str(tmp_path / "floor.png")), dtype=np.float64)
    assert png.shape[:2] == (16, 24)
    lit = png[..., :3].max(axis=-1)
    assert np.percentile(lit, 50) < 250 and lit.max() > 50       # neither white nor black


def test_xml_example_saved_where_the_readme_says_lights_the_floor(tmp_path, monkeypatch):
    """Saved as the README says (my_scene.xml in the checkout's root, here a copy of that layout:
    the luminaire path is the README's, relative to the scene), it loads and lights the floor,
    and the suite's own scene lists do not change (tests/test_regression.py)."""
    import emitters
    mi.set_variant("llvm_ad_rgb")
    emitters.register()
    xml = next(b for b in blocks("xml") if "<scene" in b)
    assert 'value="scenes/luminaires/wallwasher.ies"' in xml
    (tmp_path / "scenes").symlink_to(SCENES)
    path = tmp_path / "my_scene.xml"
    path.write_text(xml.replace('<sensor type="perspective">', '<sensor type="perspective"><film type="hdrfilm">'
                                '<integer name="width" value="16"/><integer name="height" value="16"/></film>'))
    scene = mi.load_file(str(path))
    assert len(scene.emitters()) == 1
    image = np.array(mi.render(scene, spp=4))
    assert image.mean() > 0
