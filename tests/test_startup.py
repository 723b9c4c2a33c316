"""Start-up stays light (issue 9, part 4): which heavy libraries each entry point imports.

Timings live in benchmarks/bench_startup.py; these tests check the cause instead (a fresh
interpreter, the modules it ends up with), which does not depend on the machine's load.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("numpy", "scipy", "numba", "xarray", "pandas", "matplotlib", "h5py", "pydantic")
ROOT = Path(__file__).resolve().parents[1]


def imported_after(code: str) -> set[str]:
    """Top-level packages of HEAVY present in sys.modules after running ``code``."""
    probe = (f"{code}\nimport sys, json\n"
             f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    return set(json.loads(r.stdout.strip().splitlines()[-1]))


def test_version_imports_nothing_heavy():
    code = ("import io, contextlib\nfrom pyvbi.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    assert main(['--version']) == 0")
    assert imported_after(code) == set()


def test_import_pyvbi_is_light_and_exports_resolve():
    assert imported_after("import pyvbi") == set()
    import pyvbi
    for name in pyvbi.__all__:
        assert getattr(pyvbi, name) is not None
    assert set(pyvbi.__all__) <= set(dir(pyvbi))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        pyvbi.nope  # noqa: B018


def test_help_does_not_import_the_numerical_stack():
    code = ("import io, contextlib\nfrom pyvbi.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    main(['--help'])")
    assert imported_after(code) & {"scipy", "numba", "xarray", "pandas", "matplotlib"} == set()


def test_save_does_not_need_xarray(tmp_path):
    out = tmp_path / "r.nc"
    code = ("import pyvbi\nm = pyvbi.load_model('examples/paper_2d.toml').with_analysis(dt=0.01)\n"
            f"pyvbi.solve(m).save({str(out)!r})")
    mods = imported_after(code)
    assert "xarray" not in mods and "pandas" not in mods and out.is_file()


WARM = """
import json, warnings
import numba
import pyvbi
from pyvbi import _banded, _contact, _kernels, checks
from pyvbi.bridge import Beam2D, PlateDeck
from pyvbi.solvers import warm_up
from pyvbi.vehicle import Crossing, sprung_mass

def loaded():
    return sum(len(f.overloads) for mod in (_banded, _contact, _kernels, checks) for f in vars(mod).values()
               if isinstance(f, numba.core.registry.CPUDispatcher))

bridge = {bridge}
model = pyvbi.Model(bridge, (Crossing(sprung_mass(4e4, 1.8e7), 25.0, start=0.0),),
                    analysis=pyvbi.Analysis(dt=2e-3, method={method!r}))
warm_up(model)
before = loaded()
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    pyvbi.solve(model)
print(json.dumps([before, loaded()]))
"""


@pytest.mark.parametrize(("bridge", "method"), [
    ("PlateDeck(20.0, 8.0, 0.8, 3.0e10, 0.2, nx=10, ny=4, damping_ratio=0.02)", "monolithic"),
    ("Beam2D(spans=(20.0,), EI=2e10, mass_per_length=1.2e4, elements_per_span=16, damping_ratio=0.02)", "sts"),
])
def test_warm_up_loads_what_the_run_needs(bridge, method):
    """After the CLI's warm-up, the run itself loads no compiled loop (so wall_time_s is the
    analysis): the warm-up solves the model's own first steps, whose bundles have the run's
    types (a toy beam would load the banded-product loops, not a deck's)."""
    r = subprocess.run([sys.executable, "-c", WARM.format(bridge=bridge, method=method)],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    before, after = json.loads(r.stdout.strip().splitlines()[-1])
    assert before > 0 and after == before
