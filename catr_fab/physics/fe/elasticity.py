"""Linear elasticity on quadratic tetrahedra (docs/stiffness.md §2).

Quadratic (10-node) tetrahedra, because the spine and the webs bend through the 0.1 mm wall:
linear elements lock in bending unless they are far smaller than the wall, quadratic ones carry a
linearly varying strain through each element.  scikit-fem provides the mesh, the P2 degrees of
freedom and the shape-function gradients at the quadrature points; the element matrices are
contracted here in one batched product per chunk of elements: the same matrix as ``skfem.asm``
of ``skfem.models.elasticity.linear_elasticity`` on ``ElementVector(ElementTetP2())`` (equal to
rounding, same numbering ``3 · node + component``), about 6× faster, because ``asm`` loops over
the 900 pairs of local degrees of freedom.

Isotropic material: Lamé ``λ = E ν / ((1 + ν)(1 - 2ν))``, ``μ = E / (2 (1 + ν))``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from catr_fab.physics.fe.volume import Volume

__all__ = ["lame", "P2Space", "p2_space", "stiffness_matrix", "vertex_strain"]

#: Elements per batch of the assembly: each batch's element matrices take 36 MB (5000 × 30 × 30
#: doubles).  The default level's finest mesh peaks 360 MB above the mesh in the assembly, 730 MB with
#: batches of 20,000, and is no slower (docs/stiffness.md §3).
_CHUNK = 5000


def lame(E: float, nu: float) -> tuple[float, float]:
    """Lamé constants ``(λ, μ)`` in MPa from ``E`` (MPa) and Poisson's ratio ``ν``."""
    return E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), E / (2.0 * (1.0 + nu))


class P2Space:
    """The quadratic scalar space of a :class:`Volume` (scikit-fem mesh, basis, node positions).

    nodes : int — P2 nodes (vertices, then edge midpoints); ``3 · nodes`` degrees of freedom.
    locations : (nodes, 3) float, mm.  element_nodes : (10, elements) int.
    columns : (nodes,) int — the column through the wall each node lies on: nodes with the same
    place ``(u, v)`` in the unrolled pattern share it (an edge's middle node has the mean place of
    its two ends, so the middles of a column's edges fall on it too).

    The elements are curved (isoparametric, ``skfem.MeshTet2``): each edge's midpoint node is
    the image of the edge's midpoint in the unrolled coordinates ``(u, v, r)``, so the tube's
    cylindrical faces are quadratic surfaces on the cylinder rather than flat facets inside it.
    A faceted wall is locally thinner or thicker by the chords' sagitta, which moves the
    stiffness by a few tenths of a per cent from mesh to mesh; the curved one does not.
    """

    def __init__(self, volume: Volume, curved: bool = True):
        from dataclasses import replace

        from skfem import Basis, ElementTetP2, MeshTet, MeshTet2

        self.volume = volume
        mesh = MeshTet(np.ascontiguousarray(volume.points.T), np.ascontiguousarray(volume.tets.T))
        a, b = mesh.edges
        place = np.vstack([volume.uvr[:, :2], (volume.uvr[a, :2] + volume.uvr[b, :2]) / 2.0])
        self.columns = np.unique(place, axis=0, return_inverse=True)[1].ravel()
        intorder = 2
        if curved:
            m2 = MeshTet2.from_mesh(mesh)
            nv = mesh.nvertices
            uvr = volume.uvr
            u = (uvr[a, 0] + uvr[b, 0]) / 2.0
            v = (uvr[a, 1] + uvr[b, 1]) / 2.0
            r = (uvr[a, 2] + uvr[b, 2]) / 2.0
            phi = u / volume.R_o
            doflocs = m2.doflocs.copy()
            doflocs[:, nv:] = np.vstack([r * np.cos(phi), r * np.sin(phi), v])
            mesh = replace(m2, doflocs=doflocs)
            intorder = 3  # the integrand is no longer polynomial: one degree more than exact-for-affine
        self.mesh = mesh
        self.basis = Basis(self.mesh, ElementTetP2(), intorder=intorder)
        self.nodes = int(self.basis.N)
        self.locations = np.ascontiguousarray(self.basis.doflocs.T)
        self.element_nodes = self.basis.element_dofs

    @property
    def elements(self) -> int:
        return int(self.mesh.nelements)


def p2_space(volume: Volume, curved: bool = True) -> P2Space:
    """The P2 space of ``volume`` (curved elements unless ``curved=False``)."""
    return P2Space(volume, curved)


def _element_dofs(element_nodes: np.ndarray, sl: slice) -> np.ndarray:
    en = element_nodes[:, sl].T                     # (ne, 10)
    return (3 * en[:, :, None] + np.arange(3)).reshape(len(en), 30)


def stiffness_matrix(space: P2Space, E: float, nu: float) -> sp.csr_matrix:
    """Global stiffness matrix (N/mm, ``3 nodes × 3 nodes``) of linear elasticity.

    ``K_e[(a,i),(b,j)] = ∫ λ ∂_i N_a ∂_j N_b + μ (∂_j N_a ∂_i N_b + δ_ij ∇N_a · ∇N_b) dV``,
    integrated by the basis' rule (degree 3 on curved elements; degree 2, exact, on straight ones).
    """
    lam, mu = lame(E, nu)
    b = space.basis
    nel = space.elements
    ndof = 3 * space.nodes
    K = None
    for s in range(0, nel, _CHUNK):
        sl = slice(s, min(s + _CHUNK, nel))
        G = np.stack([b.basis[a][0].grad[:, sl] for a in range(10)])       # (10, 3, ne, nq)
        G = np.ascontiguousarray(G.transpose(2, 3, 0, 1))                  # (ne, nq, 10, 3)
        ne, nq = G.shape[:2]
        G = G.reshape(ne, nq, 30)
        A = np.matmul((G * b.dx[sl][..., None]).transpose(0, 2, 1), G).reshape(ne, 10, 3, 10, 3)
        trace = np.einsum("eakbk->eab", A)
        Ke = lam * A + mu * A.transpose(0, 1, 4, 3, 2)
        for i in range(3):
            Ke[:, :, i, :, i] += mu * trace
        d = _element_dofs(space.element_nodes, sl).astype(np.int32)
        rows = np.broadcast_to(d[:, :, None], (ne, 30, 30)).ravel()
        cols = np.broadcast_to(d[:, None, :], (ne, 30, 30)).ravel()
        Kc = sp.csr_matrix((Ke.reshape(-1), (rows, cols)), shape=(ndof, ndof))
        K = Kc if K is None else K + Kc
    return K


def vertex_strain(space: P2Space, U: np.ndarray, E: float, nu: float) -> np.ndarray:
    """Equivalent (von Mises) strain ``σ_vm / E`` at every vertex of the mesh, averaged.

    ``U`` : (3 nodes,) displacement, mm.  Returns (vertices,), dimensionless.  The strain tensor
    of each element at each of its vertices (the P2 strain is linear in an element, so its
    extremes are at the vertices) is averaged over the elements that share the vertex — the
    usual nodal recovery, which converges steadily where the element-by-element values, being
    discontinuous, jump from mesh to mesh — and ``σ_vm / E`` taken from the averaged tensor.
    ``σ_vm / E`` is the strain that, like the uniaxial fibre strain of docs/model.md §3.5,
    reaches ``σ_0.2 / E`` when the material yields (von Mises).
    """
    from skfem import Basis, ElementTetP2

    _, mu = lame(E, nu)
    vertices = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    at = Basis(space.mesh, ElementTetP2(), quadrature=(vertices, np.full(4, 1.0 / 24.0)))
    nv = int(space.mesh.nvertices)
    total = np.zeros((nv, 3, 3))
    count = np.zeros(nv)
    Un = U.reshape(-1, 3)
    tets = space.mesh.t
    for s in range(0, space.elements, _CHUNK):
        sl = slice(s, min(s + _CHUNK, space.elements))
        Ue = Un[space.element_nodes[:, sl]]                                  # (10, ne, 3)
        G = np.stack([at.basis[a][0].grad[:, sl] for a in range(10)])       # (10, 3, ne, 4)
        H = np.einsum("aeI,ajeq->eqIj", Ue, G)                             # ∂u_I/∂x_j at vertex q
        eps = 0.5 * (H + H.transpose(0, 1, 3, 2))
        idx = tets[:, sl].T.ravel()
        np.add.at(total, idx, eps.reshape(-1, 3, 3))
        np.add.at(count, idx, 1.0)
    eps = total / count[:, None, None]
    dev = eps - np.trace(eps, axis1=1, axis2=2)[:, None, None] / 3.0 * np.eye(3)
    return 2.0 * mu * np.sqrt(1.5 * np.einsum("vij,vij->v", dev, dev)) / E
