"""Coupling solvers and the registry shared by the API and the CLI."""

from __future__ import annotations

from ..errors import ConfigError
from .base import Prepared, Solver, prepare
from .monolithic import Monolithic
from .sts import STS, Staggered
from .wth import WTH

SOLVERS: dict[str, type[Solver]] = {
    "monolithic": Monolithic, "wth": WTH, "sts": STS, "staggered": Staggered}


def register(cls: type[Solver]) -> type[Solver]:
    """Add a solver class to the registry under ``cls.name``."""
    SOLVERS[cls.name] = cls
    return cls


def get_solver(method: str | Solver) -> Solver:
    """A solver instance from a registered name or a solver object."""
    if isinstance(method, Solver):
        return method
    try:
        return SOLVERS[method]()
    except KeyError:
        raise ConfigError(
            f"`analysis.method` must be one of {', '.join(sorted(SOLVERS))}, got {method!r}."
        ) from None


WARM_UP_STEPS = 3
"""Steps of the model itself that :func:`warm_up` solves."""


def warm_up(model) -> None:
    """Load (or compile) the compiled loops that a run of ``model`` needs, before timing it.

    The first call of a numba loop in a process loads it from the on-disk cache (or compiles
    it) for the types of its arguments, which takes a fraction of a second; the CLI calls this
    first so that ``wall_time_s`` measures the analysis, not the start-up. It solves the model
    itself cut to :data:`WARM_UP_STEPS` steps, so exactly the specialisations of this run are
    loaded (a beam's products along the band, a deck's CSR ones: ``pyvbi._banded.SymCSR``),
    and the bridge's matrices and factor stay in its caches for the run. Bridges whose factor
    is not kept between solves (over ``pyvbi.prepared.CACHE_FACTOR_BYTES``) are skipped: the
    factorisation would be done twice, and their runs are long enough for the start-up not
    to matter; so are runs whose structure solver is OpenSees (it would build its model
    twice). A warm-up never fails a run.
    """
    import warnings

    from ..prepared import CACHE_FACTOR_BYTES, bridge_parts
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            if model.analysis.structure_solver != "builtin":
                return
            parts = bridge_parts(model.bridge)
            if parts.M.shape[0] * (parts.half_band + 1) * 8 > CACHE_FACTOR_BYTES:
                return
            short = model.with_analysis(duration=WARM_UP_STEPS * model.analysis.dt)
            get_solver(model.analysis.method).solve(short)
        except Exception:  # noqa: BLE001 - a warm-up never fails a run
            pass


__all__ = ["SOLVERS", "STS", "WTH", "Monolithic", "Prepared", "Solver", "Staggered", "get_solver", "prepare", "warm_up",
           "register"]
