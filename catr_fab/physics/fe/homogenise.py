"""Stiffness of the patterned section from one periodic cell, and the rigid-plate check (docs/stiffness.md §3).

Periodic cell (the result)
--------------------------
The slit pattern repeats every pitch ``p = d_s + d_g`` along the patterned length, so away from
its two ends the section deforms like an infinite periodic beam.  First-order homogenisation of
such a beam: the displacement is a macroscopic beam field plus a fluctuation that repeats from
cell to cell.  For axial strain ``e``, curvature ``κ_b`` in the spine plane (toward ``+x``, the
tube's own spine), lateral curvature ``κ_l`` (toward ``+y``) and twist rate ``τ``, the
displacement jumps from the face ``z = z0`` to the face ``z = z0 + p`` by

    ``Δu_x = -τ y p``,  ``Δu_y = τ x p``,  ``Δu_z = (e - κ_b x - κ_l y) p``

at every pair of matching face points ``(x, y)``.  The jump is imposed exactly (each top-face
degree of freedom is its bottom partner plus the jump), the four macroscopic strains are extra
unknowns, and the cell's energy is ``p · ½ Eᵀ D E`` with ``D`` the 4 × 4 beam stiffness (per unit
length; N, N mm, N mm²).  ``D`` is the Schur complement of the reduced stiffness on the
macroscopic unknowns.  The mesh is half the cell (mirror plane ``y = 0``,
:mod:`catr_fab.physics.fe.cell`): the axial strain and the bending in the spine plane are
symmetric about it (``u_y = 0`` on the plane), lateral bending and twist antisymmetric
(``u_x = u_z = 0``), so ``D`` is block diagonal and each block is one factorisation of half the
problem, with two right-hand sides.  The rigid motions the mirror and the periodicity leave free
(symmetric: translations along ``x`` and ``z``; antisymmetric: along ``y`` and the rotation about
the axis) are removed by pinning two degrees of freedom each; that changes no strain.

From ``C = D⁻¹`` (each resultant alone, the others zero): ``EI_bend = 1/C_bb`` is the bending
stiffness about the cell's own neutral axis (axial force zero, so the axis is where the section
chooses, as for the spine centroid of Eq. 2); ``EI_lateral = 1/C_ll``; ``GJ = 1/C_ττ``; the axial
stiffness through the neutral axis is ``EA = D_ee`` of the (axial, bending) block with the lateral
and twist resultants zero, and the neutral axis lies at ``x_n = -D_eb / D_ee``.

Rigid end plates (the check)
----------------------------
``n`` cells stacked, the face ``z = z0`` welded to a fixed rigid plate, the face ``z = z1``
welded to a rigid plate turned by a unit rotation about ``y`` and otherwise free (translations
and the other two rotations): a pure moment.  Its compliance ``c(n) = n p / EI + c_end`` is the
cells' plus a constant of the two welded ends, so ``(c(n+1) - c(n)) / p = 1/EI`` whatever the
ends do: the periodic value, once the ends' boundary layers are accounted for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from catr_fab.errors import CatrFabError
from catr_fab.physics.fe.elasticity import P2Space, stiffness_matrix

__all__ = ["MACRO", "CellResponse", "periodic_cell", "plate_compliance", "factorise", "column_rank"]

#: The macroscopic strains, in the order of :attr:`CellResponse.D`.
MACRO = ("axial", "bend", "lateral", "twist")

#: Face points closer than this (mm) in ``(x, y)`` are partners.
_MATCH = 1e-8
#: A direct solve whose relative residual exceeds this has lost the digits it needs.
_RESIDUAL = 1e-8


def column_rank(A: sp.spmatrix, columns: np.ndarray) -> np.ndarray:
    """A fill-reducing rank of ``A``'s unknowns that keeps each column through the wall together.

    ``columns[k]``: the column (in-plane place, docs/stiffness.md §3) of unknown ``k``.  The
    columns' adjacency graph (a 2D graph, 15 times smaller than ``A``'s on the default level) is
    ordered by CHOLMOD's nested dissection; every unknown of a column takes its column's rank.
    Sorting the unknowns by rank (then by index) gives the order.  On the default level's largest
    half its factor has 28M entries and takes 1.4 s (ordering 0.2 s), against 31M and 1.6 s for
    approximate minimum degree on the whole graph.
    """
    from sksparse.cholmod import analyze

    n = A.shape[0]
    _, col = np.unique(columns, return_inverse=True)
    col = col.ravel()
    S = sp.csr_matrix((np.ones(n), (np.arange(n), col)), shape=(n, int(col.max()) + 1))
    pattern = A.copy()
    pattern.data = np.ones_like(pattern.data)
    graph = (S.T @ pattern @ S).tocsc()
    rank = np.empty(graph.shape[0], dtype=np.int64)
    rank[analyze(graph, mode="simplicial", ordering_method="nesdis").P()] = np.arange(graph.shape[0])
    return rank[col]


def factorise(A: sp.spmatrix, ordering: str = "amd"):
    """Cholesky factor of a symmetric positive definite ``A``: CHOLMOD, supernodal.

    Why this solver (docs/stiffness.md §3, "The solver"): once the rigid motions are pinned the
    reduced stiffness is symmetric positive definite, so a Cholesky factor ``P A Pᵀ = L Lᵀ``
    needs no pivoting and stores one triangle where SuperLU's LU stores two, and CHOLMOD's
    supernodal kernels run on BLAS.  On the default level's largest half (110k unknowns, in the
    order of :func:`column_rank`): 1.4 s and a factor of 28M entries, against SuperLU's 8.0 s and
    59M.  The simplicial Cholesky solvers (cholespy, qdldl) took 8.5–9 s, smoothed-aggregation CG
    (pyamg) 72 s.

    ``ordering``: ``"amd"`` (approximate minimum degree) or ``"natural"`` (``A`` comes ordered,
    as :func:`periodic_cell` orders it).  It is named rather than CHOLMOD's default (which may
    switch between orderings) so that the factor, and so the last digits of the results, are the
    same wherever it runs.

    CHOLMOD's supernodal factorisation runs GNU OpenMP parallel regions, whose thread team does
    not survive a fork: a process forked after this one factorised waits for ever in its own
    first factorisation.  So the solves of a design run in fresh processes
    (:mod:`catr_fab.pipeline.fe_runs`), never in a forked one.

    Returns a callable: ``factorise(A)(B)`` solves ``A X = B``.  Raises :class:`CatrFabError`
    when ``A`` is not positive definite (a rigid motion left free).
    """
    from sksparse.cholmod import CholmodNotPositiveDefiniteError, cholesky

    try:
        return cholesky(A.tocsc(), ordering_method=ordering, mode="supernodal")
    except CholmodNotPositiveDefiniteError as exc:
        raise CatrFabError(f"stiffness: the reduced stiffness is not positive definite ({exc})") from None


def _solve(A, B, ordering: str = "amd"):
    """``A⁻¹ B`` by :func:`factorise`, refused if its relative residual exceeds :data:`_RESIDUAL`."""
    X = factorise(A, ordering)(np.ascontiguousarray(B))
    res = np.linalg.norm(A @ X - B) / max(np.linalg.norm(B), 1e-300)
    if not res < _RESIDUAL:
        raise CatrFabError(f"stiffness: direct solve residual {res:.2e} exceeds {_RESIDUAL:g}")
    return X


def _faces(space: P2Space, z0: float, z1: float):
    """P2 nodes on the two end faces, the top ones paired with their bottom partners."""
    from scipy.spatial import cKDTree

    loc = space.locations
    lo = np.flatnonzero(np.abs(loc[:, 2] - z0) < _MATCH)
    hi = np.flatnonzero(np.abs(loc[:, 2] - z1) < _MATCH)
    if len(lo) != len(hi) or not len(lo):
        raise CatrFabError(f"stiffness: end faces carry {len(lo)} and {len(hi)} nodes: the mesh is not periodic")
    dist, j = cKDTree(loc[lo, :2]).query(loc[hi, :2])
    if dist.max() > _MATCH:
        raise CatrFabError(f"stiffness: end-face nodes differ by {dist.max():.3g} mm: the mesh is not periodic")
    return lo, hi, lo[j]


#: The two halves of the problem on the half cell (docs/stiffness.md §3): which macroscopic strains
#: each carries (indices into :data:`MACRO`) and which displacement components vanish on the
#: mirror plane ``y = 0``.  Symmetric fields have ``u_y = 0`` there, antisymmetric ones
#: ``u_x = u_z = 0``.
_CASES = {"symmetric": ((0, 1), (1,)), "antisymmetric": ((2, 3), (0, 2))}


@dataclass(frozen=True)
class _Case:
    macro: tuple
    W: np.ndarray
    free: np.ndarray


@dataclass(frozen=True)
class CellResponse:
    """The homogenised beam of one periodic cell.

    D : (4, 4) — beam stiffness per unit length of the whole tube for the strains of
        :data:`MACRO` (N; N mm; N mm²).  pitch : mm.  dofs : degrees of freedom solved (both
        halves of the problem together).
    """

    D: np.ndarray
    pitch: float
    dofs: int
    _T: sp.csr_matrix
    _G: np.ndarray
    _cases: dict

    @property
    def compliance(self) -> np.ndarray:
        return np.linalg.inv(self.D)

    def stiffness(self) -> dict[str, float]:
        """``EI_bend``, ``EI_lateral``, ``GJ`` (each alone), ``EA`` and the neutral axis ``x_n`` (mm)."""
        C = self.compliance
        D = self.D
        keep, rest = [0, 1], [2, 3]
        S = D[np.ix_(keep, keep)] - D[np.ix_(keep, rest)] @ np.linalg.solve(D[np.ix_(rest, rest)], D[np.ix_(rest, keep)])
        return {"EI_bend": float(1.0 / C[1, 1]), "EI_lateral": float(1.0 / C[2, 2]), "GJ": float(1.0 / C[3, 3]),
                "EA": float(S[0, 0]), "neutral_axis": float(-S[0, 1] / S[0, 0])}

    def unit_field(self, which: str = "bend") -> np.ndarray:
        """Displacement (mm) of the half cell under unit macroscopic ``which``, the other resultants zero.

        For ``"bend"``: curvature 1/mm in the spine plane, no axial force, no lateral moment, no
        torque.  Shape ``(3 nodes,)``.
        """
        j = MACRO.index(which)
        case = next(c for c in self._cases.values() if j in c.macro)
        C = self.compliance
        E = C[:, j] / C[j, j]
        q = np.zeros(self._T.shape[1])
        q[case.free] = case.W @ E[list(case.macro)]
        G = self._G[:, list(case.macro)]
        return self._T @ q + G @ E[list(case.macro)]


def _mirror(space: P2Space) -> np.ndarray:
    """P2 nodes on the mirror plane ``y = 0`` (the half cell's edges at the spine centre and anti-spine)."""
    return np.flatnonzero(np.abs(space.locations[:, 1]) < _MATCH)


def periodic_cell(space: P2Space, E: float, nu: float, K: sp.spmatrix | None = None) -> CellResponse:
    """Solve the periodic half cell of ``space`` for the beam stiffness of the whole tube."""
    vol = space.volume
    p = vol.z1 - vol.z0
    if K is None:
        K = stiffness_matrix(space, E, nu)
    N = space.nodes
    lo, hi, partner = _faces(space, vol.z0, vol.z1)
    col = np.full(N, -1, dtype=np.int64)
    indep = np.setdiff1d(np.arange(N), hi)
    col[indep] = np.arange(len(indep))
    col[hi] = col[partner]
    nq = 3 * len(indep)
    T = sp.csr_matrix((np.ones(3 * N), (np.arange(3 * N), (3 * col[:, None] + np.arange(3)).ravel())),
                      shape=(3 * N, nq))
    x, y = space.locations[hi, 0], space.locations[hi, 1]
    G = np.zeros((3 * N, 4))
    G[3 * hi + 2, 0] = p
    G[3 * hi + 2, 1] = -x * p
    G[3 * hi + 2, 2] = -y * p
    G[3 * hi + 0, 3] = -y * p
    G[3 * hi + 1, 3] = x * p
    KG = K @ G
    Kqq = (T.T @ K @ T).tocsc()      # CSC, as CHOLMOD takes it: the halves are sliced from it without a copy
    KqE = T.T @ KG
    KEE = G.T @ KG
    del K, KG                        # the full stiffness is not needed again (the caller may let it go)
    mirror = col[np.intersect1d(_mirror(space), indep)]
    loc = space.locations
    verts = indep[indep < space.mesh.nvertices]
    A = verts[np.argmax(loc[verts, 0])]
    B = verts[np.argmin(loc[verts, 0])]
    jobs = {}
    for name, (macro, zero) in _CASES.items():
        fixed = [3 * mirror + c for c in zero]
        # Rigid motions left free by the mirror and the periodicity: translations along x and z
        # (symmetric); translation along y and rotation about the axis (antisymmetric).
        if name == "symmetric":
            fixed.append(np.array([3 * col[A], 3 * col[A] + 2]))
        else:
            fixed.append(np.array([3 * col[A] + 1, 3 * col[B] + 1]))
        free = np.setdiff1d(np.arange(nq), np.concatenate(fixed))
        jobs[name] = (list(macro), free)
    # One half after the other: CHOLMOD holds the GIL (threads gain nothing, docs/stiffness.md §3),
    # and each half's matrix and factor are freed before the next is built.
    # Each half's unknowns in the columns' nested-dissection order (column_rank), so the sliced
    # matrix comes ordered and its factor needs no permutation of its own.
    rank = column_rank(Kqq, np.repeat(space.columns[indep], 3))
    jobs = {name: (m, free[np.lexsort((free, rank[free]))]) for name, (m, free) in jobs.items()}
    solved = {name: _solve(Kqq[:, free][free], -KqE[np.ix_(free, m)], "natural") for name, (m, free) in jobs.items()}
    D = np.zeros((4, 4))
    cases, dofs = {}, 0
    for name, (m, free) in jobs.items():
        W = solved[name]
        # the half cell carries half the tube's energy
        D[np.ix_(m, m)] = 2.0 * (KEE[np.ix_(m, m)] + KqE[np.ix_(free, m)].T @ W) / p
        cases[name] = _Case(macro=tuple(m), W=W, free=free)
        dofs += len(free)
    D = 0.5 * (D + D.T)
    return CellResponse(D=D, pitch=p, dofs=dofs, _T=T, _G=G, _cases=cases)


def plate_compliance(space: P2Space, E: float, nu: float) -> float:
    """Rotation per unit moment (1/(N mm)) of ``space``'s stack between two welded rigid plates.

    The face ``z = z0`` is fixed; the face ``z = z1`` turns by a unit rotation about ``y``
    (bending toward ``+x``) with its translations along ``x`` and ``z`` free (the others vanish by
    symmetry), so the load is a pure moment.  Returns ``1 / M`` of the whole tube.
    """
    vol = space.volume
    K = stiffness_matrix(space, E, nu)
    N = space.nodes
    loc = space.locations
    lo = np.flatnonzero(np.abs(loc[:, 2] - vol.z0) < _MATCH)
    hi = np.flatnonzero(np.abs(loc[:, 2] - vol.z1) < _MATCH)
    inner = np.setdiff1d(np.arange(N), np.concatenate([lo, hi]))
    dof = (3 * inner[:, None] + np.arange(3)).ravel()
    # the symmetric half: no u_y on the mirror plane
    dof = np.setdiff1d(dof, 3 * np.intersect1d(_mirror(space), inner) + 1)
    n_in = len(dof)
    rows = [dof, 3 * hi + 0, 3 * hi + 2]
    cols = [np.arange(n_in), np.full(len(hi), n_in), np.full(len(hi), n_in + 1)]
    T = sp.csr_matrix((np.ones(n_in + 2 * len(hi)), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(3 * N, n_in + 2))
    g = np.zeros(3 * N)
    g[3 * hi + 2] = -loc[hi, 0]       # u_z = -ω_y x of the turned plate, ω_y = 1
    q = _solve((T.T @ K @ T).tocsr(), -(T.T @ (K @ g))[:, None])[:, 0]
    U = T @ q + g
    M = 2.0 * float(g @ (K @ U))      # the half cell carries half the moment
    if not M > 0:
        raise CatrFabError(f"stiffness: rigid-plate moment {M:.6g} N mm is not positive")
    return 1.0 / M
