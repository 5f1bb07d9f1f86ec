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


def test_python_example_renders_a_lit_floor(monkeypatch):
    monkeypatch.chdir(os.path.join(SCENES, ".."))
    code = blocks("python")
    example = next(c for c in code if "mi.load_dict" in c)
    example = example.replace("spp=16", "spp=2").replace('"type": "perspective",',
                                                         '"type": "perspective", "film": {"type": "hdrfilm", '
                                                         '"width": 24, "height": 16},')
    namespace = {}
    exec(compile(example, "README.md", "exec"), namespace)
    image = np.array(namespace["image"])
    assert image.shape == (16, 24, 3) and np.isfinite(image).all() and image.mean() > 0


def test_xml_example_loads_from_scenes_and_lights_the_floor(tmp_path):
    import emitters
    mi.set_variant("llvm_ad_rgb")
    emitters.register()
    xml = next(b for b in blocks("xml") if "<scene" in b)
    path = os.path.join(SCENES, "_readme_example.xml")
    with open(path, "w") as f:
        f.write(xml.replace('<sensor type="perspective">', '<sensor type="perspective"><film type="hdrfilm">'
                            '<integer name="width" value="16"/><integer name="height" value="16"/></film>'))
    try:
        scene = mi.load_file(path)
    finally:
        os.unlink(path)
    assert len(scene.emitters()) == 1
    image = np.array(mi.render(scene, spp=4))
    assert image.mean() > 0
