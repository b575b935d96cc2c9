"""Every registered display family is bound by the one template with the
framework's verbs; the image families run parse -> generate -> simulate ->
evaluate from Python and match the CLI."""
import json

import numpy as np
import pytest

import compdisp
from conftest import cli

VERBS = ["parse", "set_method", "label", "comparison", "validate", "load", "generate", "simulate", "evaluate",
         "details", "run"]


def test_every_registered_family_has_the_verbs_and_docstrings():
    assert set(compdisp.families) >= {"bitdepth", "hdr", "tonemap", "lightfield", "multiplanar", "curved", "filmic",
                                      "projector"}
    for name in compdisp.families:
        fam = getattr(compdisp, name)
        for verb in VERBS:
            fn = getattr(fam, verb)
            assert fn.__doc__ and verb in fn.__doc__, (name, verb)
        assert fam.methods, name
        for cls in ("Params", "Content", "Signals", "Perceived"):
            assert getattr(fam, cls).__doc__


def test_tonemap_from_python_matches_the_cli(tmp_path):
    out = tmp_path / "cli"
    cli("tonemap", "-o", out)
    report = json.loads((out / "report.json").read_text())
    cli_metrics = report["sections"][0]["data"]["metrics"]
    p = compdisp.tonemap.parse()
    c = compdisp.tonemap.load(None, p)
    s = compdisp.tonemap.generate(c, p)
    q = compdisp.tonemap.simulate(s, p)
    m = compdisp.tonemap.evaluate(q, c, p)
    for key, value in cli_metrics.items():
        if isinstance(value, float):
            assert m[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key
    codes, appearance = s.images()["codes"], q.images()["appearance"]
    assert codes.dtype == np.uint16 and appearance.dtype == np.float32
    assert not appearance.flags.writeable  # a view of the Perceived object's own buffer
    # The appearance is each channel's code through the display's EOTF (plus the
    # reflected ambient): one luminance per code, increasing with the code.
    for ch in range(3):
        code, light = codes[..., ch].ravel(), appearance[..., ch].ravel().astype(np.float64)
        levels = np.unique(code)
        per_code = np.array([light[code == v].min() for v in levels])
        spread = np.array([np.ptp(light[code == v]) for v in levels])
        assert spread.max() <= 1e-4 * light.max()
        assert np.all(np.diff(per_code) > 0)


def test_bitdepth_methods_and_comparison():
    p = compdisp.bitdepth.parse()
    variants = compdisp.bitdepth.comparison(p)
    assert len(variants) >= 3 and len({compdisp.bitdepth.label(v) for v in variants}) == len(variants)
    q = compdisp.bitdepth.set_method(p, compdisp.bitdepth.methods[0])
    assert compdisp.bitdepth.label(q).startswith(compdisp.bitdepth.methods[0].split("_")[0])
    with pytest.raises(compdisp.UserError, match="method"):
        compdisp.bitdepth.set_method(p, "no_such_method")
