"""compdisp: computational displays from Python.

    import compdisp
    img = compdisp.read_image("photo.png")           # float32 H x W x C
    compdisp.metrics.pu21_psnr(ref_nits, test_nits)  # every metric on NumPy arrays
    p = compdisp.lightfield.parse("examples/lightfield/layered3d.json")
    c = compdisp.lightfield.load("lf/", p)
    q = compdisp.lightfield.simulate(compdisp.lightfield.generate(c, p), p)
    compdisp.lightfield.evaluate(q, c, p)             # dict, as report.json

Every registered display family is a submodule (compdisp.families lists
them) with the framework's verbs: parse, set_method, label, comparison,
validate, load, generate, simulate, evaluate, details, run. docs/python.md is
the guide.
"""
from ._compdisp import *  # noqa: F401,F403
from ._compdisp import (UserError, __version__, families, metrics, solvers,  # noqa: F401
                        transfer)
from . import _compdisp as _native

for _name in families:
    globals()[_name] = getattr(_native, _name)
del _name
