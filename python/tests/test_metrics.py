"""NumPy arrays through every metric of compdisp.metrics, against the CLI's
`compare --json` on the same images and against NumPy formulas written from
the definitions (PSNR, the gain-gamma-offset display, PU21)."""
import math

import numpy as np
import pytest

import compdisp
from conftest import cli_json

# PU21 banding_glare parameters (Mantiuk & Azimi 2021), as DESIGN §2.2 lists them.
PU21_P = [0.353487901, 0.3734658629, 8.277049286e-05, 0.9062562627, 0.09150303166, 0.9099517204, 596.3148142]


def pu21_numpy(nits):
    y = np.clip(nits, 0.005, 10000.0)
    p = PU21_P
    return p[6] * (((p[0] + p[1] * y ** p[3]) / (1 + p[2] * y ** p[3])) ** p[4] - p[5])


def psnr_numpy(a, b, peak):
    return 10 * math.log10(peak * peak / np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """Two 8-bit RGB PNGs: a smooth image and a noisy, slightly shifted copy."""
    d = tmp_path_factory.mktemp("pair")
    rng = np.random.default_rng(7)
    y, x = np.mgrid[0:48, 0:64]
    ref = np.stack([x / 63.0, y / 47.0, 0.5 + 0.4 * np.sin(x / 5.0) * np.cos(y / 7.0)], axis=-1)
    test = np.clip(np.roll(ref, 1, axis=1) + rng.normal(0, 0.03, ref.shape), 0, 1)
    codes_ref = np.round(ref * 255).astype(np.uint16)
    codes_test = np.round(test * 255).astype(np.uint16)
    compdisp.write_png(str(d / "ref.png"), codes_ref, 8)
    compdisp.write_png(str(d / "test.png"), codes_test, 8)
    return d / "ref.png", d / "test.png", codes_ref, codes_test


def test_read_image_gives_the_codes_as_float32_without_a_copy(pair):
    ref_path, _, codes_ref, _ = pair
    a = compdisp.read_image(str(ref_path))
    assert a.dtype == np.float32 and a.shape == (48, 64, 3)
    assert not a.flags.owndata and a.base is not None  # the Image's own buffer, held by a capsule
    np.testing.assert_array_equal(np.round(a * 255).astype(np.uint16), codes_ref)
    assert compdisp.image_encoding(str(ref_path)) == "srgb"
    codes, bits = compdisp.read_codes(str(ref_path))
    assert bits == 8 and codes.dtype == np.uint16
    np.testing.assert_array_equal(codes, codes_ref)


def test_every_metric_matches_compare_json(pair):
    ref_path, test_path, _, _ = pair
    report = cli_json("compare", ref_path, test_path, "--metrics", "psnr,ssim,flip,pu21_psnr,pu21_ssim,jnd", "--json")
    m = report["metrics"]
    a, b = compdisp.read_image(str(ref_path)), compdisp.read_image(str(test_path))
    ours = {
        "psnr": compdisp.metrics.psnr(a, b, 1.0),
        "ssim": compdisp.metrics.ssim(a, b),
        "flip": compdisp.metrics.flip(a, b, encoding="srgb"),
        "pu21-psnr": compdisp.metrics.pu21_psnr(compdisp.metrics.to_absolute(a), compdisp.metrics.to_absolute(b)),
        "pu21-ssim": compdisp.metrics.pu21_ssim(compdisp.metrics.to_absolute(a), compdisp.metrics.to_absolute(b)),
        "jnd": compdisp.metrics.jnd(compdisp.metrics.to_absolute(a), compdisp.metrics.to_absolute(b)),
    }
    assert set(ours) == set(m)
    for name, value in ours.items():
        assert value == pytest.approx(m[name], rel=1e-9, abs=1e-12), name
    # compare() is the same metric set in one call (snake_case keys).
    together = compdisp.metrics.compare(a, b, ["psnr", "ssim", "flip", "pu21_psnr", "pu21_ssim", "jnd"])
    for name, value in m.items():
        assert together[name.replace("-", "_")] == pytest.approx(value, rel=1e-9, abs=1e-12)
    # Sanity of the values themselves: a noisy copy is neither identical nor unrelated.
    assert 15 < m["psnr"] < 40 and 0 < m["ssim"] < 1 and 0 < m["flip"] < 1 and m["jnd"] > 0


def test_psnr_and_pu21_against_numpy_definitions(pair):
    ref_path, test_path, _, _ = pair
    a, b = compdisp.read_image(str(ref_path)), compdisp.read_image(str(test_path))
    assert compdisp.metrics.psnr(a, b, 1.0) == pytest.approx(psnr_numpy(a, b, 1.0), rel=1e-6)
    assert compdisp.metrics.mse(a, b) == pytest.approx(np.mean((a.astype(np.float64) - b) ** 2), rel=1e-6)
    # compare's absolute luminance for sRGB content: a 2.2-gamma display, 100 cd/m² at 1000:1.
    abs_a = compdisp.metrics.to_absolute(a)
    np.testing.assert_allclose(abs_a, (100 - 0.1) * a.astype(np.float64) ** 2.2 + 0.1, rtol=1e-5)
    nits = np.geomspace(0.001, 20000, 50)
    np.testing.assert_allclose(compdisp.metrics.pu21_encode(nits), pu21_numpy(nits), rtol=1e-9, atol=1e-9)
    abs_b = compdisp.metrics.to_absolute(b)
    expected = psnr_numpy(pu21_numpy(abs_a.astype(np.float64)), pu21_numpy(abs_b.astype(np.float64)), 256.0)
    assert compdisp.metrics.pu21_psnr(abs_a, abs_b) == pytest.approx(expected, rel=1e-5)


def test_identical_images_and_bad_input():
    a = np.full((16, 16, 3), 0.5, np.float32)
    assert compdisp.metrics.psnr(a, a) == math.inf
    assert compdisp.metrics.ssim(a, a) == pytest.approx(1.0)
    assert compdisp.metrics.flip(a, a) == pytest.approx(0.0, abs=1e-7)
    with pytest.raises(compdisp.UserError, match="16x16"):
        compdisp.metrics.psnr(a, np.zeros((16, 8, 3), np.float32))
    with pytest.raises(ValueError, match="channels"):
        compdisp.metrics.psnr(np.zeros((4, 4, 2), np.float32), np.zeros((4, 4, 2), np.float32))
    with pytest.raises(compdisp.UserError, match="no-such.png"):
        compdisp.read_image("no-such.png")


def test_transfer_functions_against_their_standards():
    v = np.linspace(0, 1, 101)
    srgb = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(compdisp.transfer.srgb_to_linear(v), srgb, atol=1e-6)
    np.testing.assert_allclose(compdisp.transfer.linear_to_srgb(compdisp.transfer.srgb_to_linear(v)), v, atol=1e-6)
    # SMPTE ST 2084: m1 = 2610/16384, m2 = 2523/4096 * 128, c1 = 3424/4096, c2 = 2413/4096 * 32, c3 = 2392/4096 * 32.
    m1, m2 = 2610 / 16384, 2523 / 4096 * 128
    c1, c2, c3 = 3424 / 4096, 2413 / 4096 * 32, 2392 / 4096 * 32
    e = v ** (1 / m2)
    pq = 10000 * (np.maximum(e - c1, 0) / (c2 - c3 * e)) ** (1 / m1)
    np.testing.assert_allclose(compdisp.transfer.pq_eotf(v), pq, rtol=1e-9, atol=1e-9)
    # (PQ of 0 cd/m² is c1^m2 = 7.3e-7, not 0: the curve does not pass through the origin.)
    np.testing.assert_allclose(compdisp.transfer.pq_inverse_eotf(pq[1:]), v[1:], rtol=1e-9)
    # BT.2100 HLG OETF: sqrt(3E) up to 1/12, a ln(12E - b) + c above.
    a, b, c = 0.17883277, 0.28466892, 0.55991073
    hlg = np.where(v <= 1 / 12, np.sqrt(3 * v), a * np.log(np.maximum(12 * v - b, 1e-12)) + c)
    np.testing.assert_allclose(compdisp.transfer.hlg_oetf(v), hlg, atol=1e-7)
    d = compdisp.transfer.GainGammaOffset(peak_nits=200, black_nits=0.5, gamma=2.4)
    np.testing.assert_allclose(d.luminance(v), (200 - 0.5) * v ** 2.4 + 0.5, rtol=1e-12)
