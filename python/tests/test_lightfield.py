"""Layered 3D solved from Python on a small light field scores the same PSNR
as the CLI on the same input; the family verbs' objects hold real arrays."""
import json
import os

import numpy as np
import pytest

import compdisp
from conftest import EXAMPLES, cli

SCENE = {"type": "lightfield_scene", "views": [3, 3], "resolution": [40, 30], "pitch_mm": 0.5, "fov_deg": 10,
         "supersample": 1,
         "planes": [{"depth_mm": -6, "size_mm": [12, 10], "texture": "noise", "period_mm": 1.5},
                    {"depth_mm": 4, "center_mm": [3, 2], "size_mm": [6, 5], "texture": "checker", "period_mm": 1}]}
DISPLAY = os.path.join(EXAMPLES, "lightfield", "layered3d.json")
OVERRIDES = ["/evaluate/dof_curve=false"]  # the depth-of-field curve is extra solves, for the report only


@pytest.fixture(scope="module")
def lightfield(tmp_path_factory):
    d = tmp_path_factory.mktemp("lf")
    (d / "scene.json").write_text(json.dumps(SCENE))
    cli("lightfield", "synth", d / "scene.json", "-o", d / "lf")
    return d


def test_layered3d_in_python_gets_the_cli_psnr(lightfield):
    out = lightfield / "cli"
    cli("lightfield", lightfield / "lf", "-d", DISPLAY, "--set", OVERRIDES[0], "--eval", "fast", "-o", out)
    report = json.loads((out / "report.json").read_text())
    cli_metrics = report["sections"][0]["data"]["metrics"]

    p = compdisp.lightfield.parse(DISPLAY, overrides=OVERRIDES)
    assert p.label == "layered3d"
    c = compdisp.lightfield.load(str(lightfield / "lf"), p)
    s = compdisp.lightfield.generate(c, p)
    q = compdisp.lightfield.simulate(s, p)
    m = compdisp.lightfield.evaluate(q, c, p, "fast")
    assert m["psnr"] == pytest.approx(cli_metrics["psnr"], abs=1e-9)
    assert m["psnr_central"] == pytest.approx(cli_metrics["psnr_central"], abs=1e-9)
    assert m["psnr"] > 15  # a sanity bound: five layers reproduce the 3x3 views

    # Five attenuating layers of transmittance in [t_min, 1], the 3x3 views reconstructed.
    layers = s.images()
    values = [layers[f"layer{k}"] for k in range(5)]
    assert all(v.shape == (30, 40, 3) for v in values)
    assert all(v.min() >= 0.001 - 1e-6 and v.max() <= 1 + 1e-6 for v in values)
    codes = layers["layer_codes0"]
    assert codes.dtype == np.uint16 and codes.max() <= 255
    views = q.images()
    assert sum(k.startswith("view") for k in views) == 9
    details = compdisp.lightfield.details(s, p)
    assert details["iterations"] == 15


def test_run_writes_the_cli_output(lightfield):
    out = lightfield / "run"
    compdisp.lightfield.run(DISPLAY, str(lightfield / "lf"), output=str(out), overrides=OVERRIDES, eval="none")
    assert (out / "report.json").exists()
    assert len(list((out / "signals").glob("*.png"))) >= 5


def test_parse_from_a_dict_and_errors():
    with open(DISPLAY) as f:
        text = "\n".join(line for line in f if not line.lstrip().startswith("//"))
    d = json.loads(text)
    d["evaluate"]["dof_curve"] = False
    p = compdisp.lightfield.parse(d)
    assert p.label == "layered3d"
    d["layers"]["count"] = 0
    with pytest.raises(compdisp.UserError, match="/layers/count"):
        compdisp.lightfield.parse(d)
    with pytest.raises(compdisp.UserError, match="unknown"):
        compdisp.lightfield.parse({"type": "lightfield", "method": "layered3d", "no_such_key": 1})
    with pytest.raises(compdisp.UserError, match="tensor"):
        compdisp.lightfield.parse(d | {"layers": {"count": 5}}, method="no_such_method")


def test_a_method_written_in_python_scored_by_compdisp(lightfield):
    """Layer patterns computed in NumPy, simulated and evaluated by compdisp."""
    p = compdisp.lightfield.parse(DISPLAY, overrides=OVERRIDES)
    c = compdisp.lightfield.load(str(lightfield / "lf"), p)
    h, w, ch, k, frames = compdisp.lightfield.layer_shape(c, p)
    assert (h, w, ch, k, frames) == (30, 40, 3, 5, 1)

    # compdisp's own layers, handed back as arrays: the same simulation, the same score.
    s = compdisp.lightfield.generate(c, p)
    ours = compdisp.lightfield.evaluate(compdisp.lightfield.simulate(s, p), c, p, "fast")
    layers = [np.array(s.images()[f"layer{i}"]) for i in range(k)]
    again = compdisp.lightfield.signals_from_layers(c, p, layers)
    np.testing.assert_array_equal(again.images()["layer_codes0"], s.images()["layer_codes0"])
    same = compdisp.lightfield.evaluate(compdisp.lightfield.simulate(again, p), c, p, "fast")
    assert same["psnr"] == ours["psnr"]

    # A naive method in NumPy: every layer the fifth root of the central view
    # (linear light), so the product along a ray is right for the central view
    # only; every other view sees the layers shifted by parallax.
    views = c.images()
    central = compdisp.transfer.srgb_to_linear(views["view4"]).astype(np.float32)
    naive = [np.clip(central, 0.001, 1.0) ** (1.0 / k)] * k
    m = compdisp.lightfield.evaluate(compdisp.lightfield.simulate(
        compdisp.lightfield.signals_from_layers(c, p, naive), p), c, p, "fast")
    assert m["psnr_central"] > m["psnr"] + 3  # right where it was aimed, wrong elsewhere
    assert m["psnr_central"] > 30  # only the 8-bit layer codes stand between it and the target
    assert ours["psnr"] > m["psnr"]  # Layered 3D's SART beats it over all views

    with pytest.raises(ValueError, match="5 layers x 1 frames"):
        compdisp.lightfield.signals_from_layers(c, p, naive[:3])
    with pytest.raises(ValueError, match="30 x 40 x 3"):
        compdisp.lightfield.signals_from_layers(c, p, [np.zeros((30, 41, 3), np.float32)] * 5)
