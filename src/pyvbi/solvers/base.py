"""What every coupling solver shares: the prepared problem and the solver protocol.

A solver's public :meth:`Solver.solve` does the bookkeeping (preparation, timing,
warnings, status); each method implements the private hook :meth:`Solver._run`, which
receives a :class:`~pyvbi.prepared.Prepared` problem and returns a :class:`RunOutput`.
A new method must provide ``name`` and ``_run``; it may override ``iterative`` (False for
direct methods).

The contract on failure is the same for every method: a divergence (non-finite or growing
error) raises :class:`~pyvbi.errors.ConvergenceError` with ``details``; an iteration
budget exhausted while still contracting returns a RunOutput with ``status =
"not_converged"``, ``converged = False`` and a ``message`` saying what to change.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..checks import post_run_checks, pre_run_checks
from ..model import Model
from ..prepared import BridgeOperator, Prepared, prepare
from ..results import Result


@dataclass
class RunOutput:
    """What a solver's ``_run`` returns (SI units).

    Attributes
    ----------
    contact_force : ndarray, shape (nt, n_w)
        Compressive contact forces, N.
    vehicle_q, vehicle_v, vehicle_a : ndarray, shape (nt, n_v)
    bridge_w, bridge_v, bridge_a : ndarray, shape (nt, n_out)
        Solved-variable bridge response at the output points (m, m/s, m/s^2).
    full_q, full_v, full_a : ndarray, shape (nt, n_dof) or (0, n_dof)
    converged : bool or None
        None for methods that do not iterate.
    iterations : int
        Passes of a partitioned method (WTH: window-iterations; STS: corrector passes
        summed over the steps); 0 for direct methods.
    final_error : float or None
    error_history : ndarray, shape (n_iter, n_w), optional
    status : {"success", "not_converged"}
    message : str
    coupling : dict
        Partitioned methods: ``coupling``, ``window``, ``windows``, ``bridge_passes``.
    extra : dict
        Optional arrays and figures (see ``pyvbi.results.EXTRA_VARIABLES``).
    """

    contact_force: np.ndarray
    vehicle_q: np.ndarray
    vehicle_v: np.ndarray
    vehicle_a: np.ndarray
    bridge_w: np.ndarray
    bridge_v: np.ndarray
    bridge_a: np.ndarray
    full_q: np.ndarray | None = None
    full_v: np.ndarray | None = None
    full_a: np.ndarray | None = None
    converged: bool | None = None
    iterations: int = 0
    final_error: float | None = None
    error_history: np.ndarray | None = None
    status: str = "success"
    message: str = ""
    coupling: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    @classmethod
    def from_outputs(cls, out, **kw) -> RunOutput:
        """From the compiled loops' :class:`~pyvbi._kernels.Outputs` bundle."""
        return cls(out.R, out.qv, out.vv, out.av, out.w, out.v, out.a, out.full_q, out.full_v,
                   out.full_a, **kw)


class Solver:
    """Base class of the coupling solvers.

    Subclasses set ``name`` and implement ``_run(prepared, warnings) -> RunOutput``.
    """

    name = "base"
    iterative = False
    screening = True
    """Iterative methods predict convergence before iterating (see pyvbi.screening)."""

    chunk_steps = 5000
    """Steps per call of a compiled loop; progress is reported between calls. The per-step
    solvers build the contact path of one chunk at a time, so this also bounds their memory
    beyond the stored outputs."""

    def solve(self, model: Model, progress=None) -> Result:
        """Run the analysis and return a :class:`~pyvbi.results.Result` (SI units).

        Parameters
        ----------
        model : Model
        progress : callable, optional
            ``progress(fraction, text)`` is called as the run advances (fraction in [0, 1]
            for stepping solvers; WTH reports each pass with fraction = pass/max_iterations).
        """
        self._progress = progress
        warnings: list[str] = []
        t0 = time.perf_counter()
        p = prepare(model)
        pre_run_checks(p, warnings)
        screening = self._screen(p, warnings)
        raw = self._run(p, warnings)
        if screening:
            raw.extra["screening"] = screening
        wall = time.perf_counter() - t0
        res = Result.from_raw(p, self.name, raw, warnings, wall)
        self._post_checks(p, res)
        return res

    def _chunks(self, nt: int):
        """Step ranges (k0, k1) covering 1..nt-1, reporting progress after each one."""
        k0 = 1
        while k0 < nt:
            k1 = min(nt, k0 + self.chunk_steps)
            yield k0, k1
            self._report((k1 - 1) / max(nt - 1, 1), f"step {k1 - 1} of {nt - 1}")
            k0 = k1

    def _report(self, fraction: float, text: str) -> None:
        cb = getattr(self, "_progress", None)
        if cb is not None:
            cb(float(fraction), text)

    def _screen(self, p: Prepared, warnings: list[str]) -> dict | None:
        """Predict convergence before iterating (iterative methods only)."""
        if not (self.iterative and self.screening):
            return None
        from ..screening import screen
        return screen(p, self.name, warnings)

    def _run(self, p: Prepared, warnings: list[str]) -> RunOutput:  # pragma: no cover
        raise NotImplementedError

    def _post_checks(self, p: Prepared, res: Result) -> None:
        post_run_checks(p, res)


__all__ = ["BridgeOperator", "Prepared", "RunOutput", "Solver", "prepare"]
