"""Bridges with massless DOFs: a positive semi-definite mass matrix, taken exactly.

Independent truth: the same model with the massless DOFs statically (Guyan) condensed out.
The condensation is exact when the massless DOFs carry no damping and no load: here the
massless DOFs are a beam's rotations (their rows and columns of M zeroed), the lane
interpolates w linearly between the nodes (no load on the rotations) and the damping is mass
proportional (C = a M, zero on the rotations). Every solver and the modal model must then
give the condensed model's answer to round-off.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from pyvbi import Analysis, Beam2D, ConfigError, Crossing, Model, ModelError, solve
from pyvbi.bridge._mass import check_mass, condensed_modes, consistent_acceleration, massless_dofs
from pyvbi.bridge._modes import lowest_modes
from pyvbi.bridge.external import MatrixStructure
from pyvbi.bridge.modal import ModalBridge
from pyvbi.integrate import LINEAR_ACCELERATION
from pyvbi.prepared import initial_accelerations, prepare
from pyvbi.road import ISO8608
from pyvbi.vehicle import moving_mass, quarter_car

pytestmark = pytest.mark.filterwarnings("ignore::pyvbi.errors.PyvbiWarning")   # starts on the deck, contact

BEAM = Beam2D(spans=(12.0, 18.0), EI=2e10, mass_per_length=1.2e4, elements_per_span=6)
TIGHT = 1e-10


def massless_pair(beam=BEAM, a=0.4):
    """(full, condensed): the beam with massless rotations, and its w DOFs after condensation."""
    M, _, K = beam.matrices()
    dm = beam.dof_map.reshape(-1, 2)
    rot = dm[:, 1][dm[:, 1] >= 0]
    keep = np.ones(M.shape[0])
    keep[rot] = 0.0
    D = sp.diags(keep)
    M0 = (D @ M @ D).tocsr()
    M0.eliminate_zeros()
    w = dm[:, 0]
    full = MatrixStructure(M0, K, beam.nodes, w, rayleigh=(a, 0.0), spans=beam.spans,
                           gravity_dofs=w[w >= 0])
    p = np.flatnonzero(keep)
    z = np.flatnonzero(keep == 0)
    Kd = K.toarray()
    Kc = Kd[np.ix_(p, p)] - Kd[np.ix_(p, z)] @ np.linalg.solve(Kd[np.ix_(z, z)], Kd[np.ix_(z, p)])
    pos = np.full(M.shape[0], -1)
    pos[p] = np.arange(p.size)
    wc = np.where(w >= 0, pos[np.maximum(w, 0)], -1)
    cond = MatrixStructure(M[p][:, p], 0.5 * (Kc + Kc.T), beam.nodes, wc, rayleigh=(a, 0.0), spans=beam.spans,
                           gravity_dofs=wc[wc >= 0])
    return full, cond


def crossing_model(bridge, **analysis):
    cars = (Crossing(quarter_car(3800.0, 400.0, 4e5, 1e4, 1.75e6, 800.0), 22.0, 1.0),   # on the deck at t = 0
            Crossing(moving_mass(600.0), 18.0, 4.0))                                    # wheel inertia on N
    return Model(bridge, cars, road=ISO8608("B", seed=9),
                 analysis=Analysis(dt=1e-3, tolerance=1e-12, **analysis), output_points=(5.0, 20.0))


def rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_massless_rotations_are_found_and_the_pair_is_consistent():
    full, cond = massless_pair()
    M = full.matrices()[0]
    assert massless_dofs(M).size == BEAM.n_dof - cond.n_dof
    w_full, _ = full.modes(6)
    w_cond, _ = cond.modes(6)
    assert rel(w_full, w_cond) < 1e-12


@pytest.mark.parametrize("method", ["monolithic", "wth", "sts"])
@pytest.mark.parametrize("analysis", [{}, {"self_weight": True}, {"self_weight": True, "static_split": True}])
def test_massless_dofs_equal_the_condensed_model(method, analysis):
    full, cond = massless_pair()
    ref = solve(crossing_model(cond, **analysis), method)
    res = solve(crossing_model(full, **analysis), method)
    if method != "monolithic":
        # criterion (7) at 1e-12 sits at round-off: at a step whose last correction lands at
        # the threshold, STS may take one iteration more or fewer between two equal models
        # (a change of summation order in a product flips a few dozen of the 1445 steps)
        assert res.converged == ref.converged
        if method == "sts":
            steps = np.abs(res.extra["iterations_per_step"] - ref.extra["iterations_per_step"])
            assert steps.max() <= 1 and np.count_nonzero(steps) <= 0.05 * steps.size
        else:
            assert abs(res.iterations - ref.iterations) <= 2
    for name in ("bridge_w", "bridge_v", "bridge_a", "contact_force", "vehicle_q", "vehicle_a"):
        assert rel(getattr(res, name), getattr(ref, name)) < TIGHT, name


def test_modal_model_of_massless_dofs_equals_the_condensed_modal_model():
    full, cond = massless_pair()
    ref = solve(crossing_model(ModalBridge(cond, 8)), "monolithic")
    res = solve(crossing_model(ModalBridge(full, 8)), "monolithic")
    for name in ("bridge_w", "bridge_a", "contact_force"):
        assert rel(getattr(res, name), getattr(ref, name)) < TIGHT, name
    # all the finite modes: the modal model is the FE model
    n = cond.n_dof
    allm = solve(crossing_model(ModalBridge(full, n)), "monolithic")
    fe = solve(crossing_model(full), "monolithic")
    assert rel(allm.bridge_w, fe.bridge_w) < 1e-9 and rel(allm.contact_force, fe.contact_force) < 1e-9


def test_initial_accelerations_follow_statically_on_the_massless_dofs():
    """a_P from the massive rows (wheel inertia included), a_Z = -K_ZZ^-1 K_ZP a_P; not zero."""
    full, cond = massless_pair()
    pf, pc = prepare(crossing_model(full, store_full_state=True)), prepare(crossing_model(cond))
    af, _ = initial_accelerations(pf, pf.q_init, 0 * pf.q_init, pf.qv_init, 0 * pf.qv_init)
    ac, _ = initial_accelerations(pc, pc.q_init, 0 * pc.q_init, pc.qv_init, 0 * pc.qv_init)
    M, _, K = full.matrices()
    z = massless_dofs(M)
    p = np.setdiff1d(np.arange(M.shape[0]), z)
    assert np.abs(af[z]).max() > 1e-3 * np.abs(af[p]).max()
    Kd = K.toarray()
    np.testing.assert_allclose(af[z], -np.linalg.solve(Kd[np.ix_(z, z)], Kd[np.ix_(z, p)] @ af[p]), rtol=1e-10)
    # the massive part equals the condensed model's acceleration (same DOFs, up to the renumbering)
    w_full = full.contact_rows(np.array([5.0, 20.0])).apply(af)
    w_cond = cond.contact_rows(np.array([5.0, 20.0])).apply(ac)
    assert rel(w_full, w_cond) < 1e-10


def test_sparse_eigensolution_with_massless_dofs_equals_the_condensed_dense_one():
    """More than 400 massive DOFs: shift-invert Lanczos with M semi-definite, no infinite modes.

    The dense condensed solution is the less accurate one on this fine mesh (its lowest
    eigenvalues carry eps times the condition number of K_c, ~1e-8): the sparse shapes satisfy
    the massless rows' constraint phi_Z = T phi_P to 1e-14.
    """
    from pyvbi.bridge._mass import condense
    long = Beam2D(spans=(60.0, 80.0, 70.0), EI=2e10, mass_per_length=1.2e4, elements_per_span=150)
    full, _ = massless_pair(long)
    M, _, K = full.matrices()
    w, phi = lowest_modes(M, K, 10, {})
    w2, phi_ref = condensed_modes(M, K, 10)
    assert np.all(np.isfinite(w)) and rel(w, np.sqrt(w2)) < 1e-7
    np.testing.assert_allclose(phi.T @ M @ phi, np.eye(10), atol=1e-12)
    sign = np.sign(np.einsum("ij,ij->j", phi, M @ phi_ref))
    assert np.abs(phi - phi_ref * sign).max() < 1e-7 * np.abs(phi).max()
    p, z, _, _, T = condense(M, K)
    assert np.abs(phi[z] - T @ phi[p]).max() < 1e-12 * np.abs(phi).max()


def test_modes_are_capped_at_the_massive_dofs():
    full, cond = massless_pair()
    w, phi = full.modes(full.n_dof)
    assert w.size == cond.n_dof and np.all(np.isfinite(w))
    with pytest.raises(ConfigError, match="finite modes") as exc:
        ModalBridge(full, cond.n_dof + 1)
    assert "\n" not in str(exc.value)


def test_conditionally_stable_newmark_is_refused_with_massless_dofs():
    full, cond = massless_pair()
    solve(crossing_model(cond, newmark_bridge=LINEAR_ACCELERATION), "monolithic")   # runs: finite limit
    with pytest.raises(ConfigError, match="massless DOFs") as exc:
        solve(crossing_model(full, newmark_bridge=LINEAR_ACCELERATION), "monolithic")
    assert "\n" not in str(exc.value) and "trapezoidal" in str(exc.value)


def test_indefinite_or_badly_singular_mass_is_a_one_line_error():
    M, _, K = BEAM.matrices()
    dm = BEAM.dof_map.reshape(-1, 2)
    i, j = dm[2, 0], dm[2, 1]
    bad = M.tolil()
    bad[i, i] = 0.0                       # a zero diagonal with mass coupling: indefinite
    with pytest.raises(ModelError, match="not positive semi-definite") as exc:
        MatrixStructure(bad.tocsr(), K, BEAM.nodes, dm[:, 0])
    assert "\n" not in str(exc.value)
    neg = M.tolil()
    neg[i, i] = -neg[i, i]
    with pytest.raises(ModelError, match="not positive semi-definite"):
        MatrixStructure(neg.tocsr(), K, BEAM.nodes, dm[:, 0])
    e = np.zeros(M.shape[0])
    e[[i, j]] = 1.0
    rank1 = sp.csr_matrix(np.outer(e, e) * 1e3)   # singular, yet no zero row on the two DOFs
    with pytest.raises(ModelError, match="singular without zero rows") as exc:
        check_mass("mass", rank1[[i, j]][:, [i, j]])
    assert "\n" not in str(exc.value)
    with pytest.raises(ModelError, match="no mass"):
        MatrixStructure(0 * M, K, BEAM.nodes, dm[:, 0])


def test_consistent_acceleration_without_massless_dofs_is_a_plain_solve():
    M, _, K = BEAM.matrices()
    r = np.random.default_rng(1).standard_normal(M.shape[0])
    np.testing.assert_allclose(M @ consistent_acceleration(M, K, r), r, rtol=1e-10, atol=1e-12 * np.abs(r).max())
