"""3D linear elastic solids on scikit-fem: stiffness, mass, hysteretic damping per region.

The weak forms read like the math (thesis Eq 4.1):

    k(u, v) = ∫ 2μ ε(u):ε(v) + λ tr ε(u) tr ε(v) dΩ,     m(u, v) = ∫ ρ u·v dΩ.

Each region is assembled once per unit modulus and unit density (K̂_r, M̂_r). Because K is
linear in E at fixed ν, changing a region's Young's modulus, density or loss factor
(:meth:`FEModel.set_material`) costs nothing; only a new ν re-assembles that region.
The model's matrices are then

    K = Σ_r E_r K̂_r,   K_η = Σ_r η_r E_r K̂_r,   M = Σ_r ρ_r M̂_r,   A(ω) = K + iK_η − ω²M.

Elements: hexahedra (trilinear / triquadratic) and tetrahedra (P1 / P2); quadrature orders
are the exact ones for affine elements (scikit-fem's default over-integrates). The forms above are
what :func:`element_matrices` integrates on scikit-fem's scalar basis, vectorised over all elements
(one batched product per element block instead of one form call per pair of the 81 local functions of a
triquadratic hexahedron: 30× faster, equal to scikit-fem's own assembly of the forms to round-off;
``tests/test_solvers.py``).
DOF layout: node k carries DOFs 3k, 3k+1, 3k+2 (ux, uy, uz).
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp
import skfem
from scipy.spatial import cKDTree
from skfem.helpers import ddot, dot, sym_grad, trace

from ..budget import check_memory
from ..errors import InputError
from .materials import Material
from .mesh import MeshData


@skfem.BilinearForm
def elastic_stiffness(u, v, w):
    """2μ ε(u):ε(v) + λ tr ε(u) tr ε(v), with (λ, μ) per unit Young's modulus in ``w``."""
    eu, ev = sym_grad(u), sym_grad(v)
    return 2.0 * w["mu"] * ddot(eu, ev) + w["lam"] * trace(eu) * trace(ev)


@skfem.BilinearForm
def unit_mass(u, v, _):
    """u·v (density 1)."""
    return dot(u, v)


def element_matrices(basis: skfem.CellBasis, lam: float, mu: float, chunk: int = 512):
    """Global stiffness (per unit E: Lamé λ, μ) and unit-density mass of the vector field on the scalar
    ``basis`` (DOF 3k + c = component c of scalar DOF k, scikit-fem's vector layout).

        K_e[(a,i),(b,j)] = ∫ λ ∂ᵢN_a ∂ⱼN_b + μ (δᵢⱼ ∇N_a·∇N_b + ∂ⱼN_a ∂ᵢN_b) dV,
        M_e[(a,i),(b,j)] = δᵢⱼ ∫ N_a N_b dV

    — :func:`elastic_stiffness` and :func:`unit_mass` on the same quadrature.

    Assembled on the scalar pattern: the scalar DOF pairs (a, b) of every element are sorted into the
    scalar CSR pattern once (:func:`_scalar_plan`); in the vector CSR each scalar entry is a 3 × 3 block, so
    K's entry ((a,i),(b,j)) has a known place, and each block of elements is added into K's data there
    (``np.add.at``, in element order). No COO list of (3n)² index pairs per element is made, converted and
    sorted: the assembly touches a fraction of the memory, and on a machine where first touching memory is
    dear that is most of its time (the arm: 3–10× faster). M is the scalar mass ⊗ I₃ (the values of
    assembling M_e, without its structural zeros). Equal to the COO assembly to round-off (the order of
    the sums differs), and to scikit-fem's forms (``tests/test_solvers.py``)."""
    n = basis.Nbfun
    G = np.stack([basis.basis[a][0].grad for a in range(n)])  # (n, 3, nel, nq)
    N = np.stack([np.asarray(basis.basis[a][0]) for a in range(n)])  # (n, nel, nq)
    dx = basis.dx  # (nel, nq)
    edofs = basis.element_dofs  # (n, nel)
    nel, nd = edofs.shape[1], basis.N
    indptr, indices, pos = _scalar_plan(edofs, nd)  # pos (nel, n, n): place of (a, b) in the scalar CSR
    length = np.diff(indptr)
    r = edofs.T  # (nel, n): each element row's scalar DOF
    # entry ((r, i), (c, j)) of the vector CSR: row 3r + i starts at 9·indptr[r] + 3·i·len(r), and c's block
    # of three columns at 3·(rank of c in row r) after it, so its place is 6·indptr[r] + 3·pos + 3·i·len(r) + j
    ij = np.arange(3)
    kdata, mdata = np.zeros(9 * indices.size), np.zeros(indices.size)
    for s in range(0, nel, chunk):
        e = slice(s, min(s + chunk, nel))
        g = np.transpose(G[:, :, e], (2, 3, 0, 1)).reshape(-1, dx.shape[1], 3 * n)  # (ne, nq, 3n): index 3a+i
        w = dx[e][:, :, None]
        P = np.matmul(np.transpose(g, (0, 2, 1)), g * w).reshape(-1, n, 3, n, 3)  # Σ_q ∂ᵢN_a ∂ⱼN_b dV
        inner = np.transpose(P, (0, 1, 4, 3, 2)).copy()  # ∂ⱼN_a ∂ᵢN_b, then + δᵢⱼ ∇N_a·∇N_b
        inner[:, :, ij, :, ij] += np.einsum("eakbk->eab", P)[None]
        row = (6 * indptr[r[e]])[:, :, None, None, None] + 3 * (ij[:, None, None] * length[r[e]][:, :, None, None, None])
        place = row + (3 * pos[e])[:, :, None, :, None] + ij  # (ne, n, 3, n, 3)
        np.add.at(kdata, place.ravel(), (lam * P + mu * inner).ravel())
        v = np.transpose(N[:, e], (1, 2, 0))  # (ne, nq, n)
        np.add.at(mdata, pos[e].ravel(), np.matmul(np.transpose(v, (0, 2, 1)), v * w).ravel())  # ∫ N_a N_b dV
    vlen = np.repeat(3 * length, 3)  # row 3r + i: for each scalar column c of row r, columns 3c, 3c + 1, 3c + 2
    vptr = np.zeros(3 * nd + 1, indices.dtype)
    vptr[1:] = np.cumsum(vlen)
    rows = np.repeat(np.arange(3 * nd, dtype=indices.dtype), vlen)
    src = 3 * indptr[rows // 3] + (np.arange(vptr[-1], dtype=indices.dtype) - vptr[rows])
    K = sp.csr_matrix((kdata, (3 * indices[:, None] + ij).ravel()[src], vptr), shape=(3 * nd, 3 * nd))
    Ms = sp.csr_matrix((mdata, indices, indptr), shape=(nd, nd))
    return K, sp.kron(Ms, sp.identity(3, format="csr"), format="csr")


def _scalar_plan(edofs, n_dofs: int):
    """The scalar CSR pattern (indptr, indices: sorted, 32-bit where 9× its entries fit) of all element DOF
    pairs and, per element, the place of each pair (a, b) in it (nel, n, n)."""
    n, nel = edofs.shape
    ed = edofs.T.astype(np.int64)  # (nel, n)
    uniq, inv = np.unique((ed[:, :, None] * n_dofs + ed[:, None, :]).ravel(), return_inverse=True)
    idx = np.int32 if 9 * uniq.size < 2**31 - 1 else np.int64
    indptr = np.searchsorted(uniq // n_dofs, np.arange(n_dofs + 1)).astype(idx)
    return indptr, (uniq % n_dofs).astype(idx), inv.reshape(nel, n, n).astype(idx)


#: peak bytes of assembly per entry of the element matrices (the scalar basis at the quadrature points, its
#: gradients stacked, K's data and pattern): measured 48 and 45 bytes per (3n)² entry of the 27-node
#: hexahedra of the link arm at 2 426 and 3 394 elements (peak RSS 0.80 and 1.04 GB), with a margin
ASSEMBLY_BYTES_PER_ENTRY = 60

_ELEMENTS = {
    (skfem.MeshHex1, 1): (skfem.ElementHex1, 2, 2),
    (skfem.MeshHex1, 2): (skfem.ElementHex2, 4, 4),
    (skfem.MeshTet1, 1): (skfem.ElementTetP1, 0, 2),
    (skfem.MeshTet1, 2): (skfem.ElementTetP2, 2, 4),
}


class FEModel:
    """A 3D elastic solid: mesh regions with materials, assembled per region.

    Parameters
    ----------
    mesh : MeshData or skfem.Mesh (regions = ``mesh.subdomains``; none → one region ``"all"``)
    materials : {region name: Material}; one Material applies to every region
    order : 1 or 2 (element polynomial degree)
    """

    def __init__(self, mesh, materials, order: int = 2):
        md = mesh if isinstance(mesh, MeshData) else MeshData(mesh)
        self.mesh = md.mesh
        self.vertex_sets = dict(md.point_sets)
        key = (type(self.mesh), order)
        if key not in _ELEMENTS:
            raise InputError(f"no element for {type(self.mesh).__name__} of order {order} (use 1 or 2)")
        elem, self._iK, self._iM = _ELEMENTS[key]
        local = 3 * elem().doflocs.shape[0]
        check_memory(ASSEMBLY_BYTES_PER_ENTRY * local**2 * self.mesh.nelements,
                     f"assembling K and M on {self.mesh.nelements} {type(self.mesh).__name__[4:-1].lower()} elements "
                     f"of order {order}", "check the element size (mesh_size), or use a coarser mesh")
        self.element = skfem.ElementVector(elem())
        self.order = order
        subdomains = self.mesh.subdomains or {"all": np.arange(self.mesh.nelements)}
        self.regions = {k: np.asarray(v) for k, v in subdomains.items()}
        if isinstance(materials, Material):
            materials = {r: materials for r in self.regions}
        unknown = set(materials) - set(self.regions)
        if unknown:
            raise InputError(f"material given for unknown region(s) {sorted(unknown)}; "
                             f"the mesh has regions {sorted(self.regions)}")
        missing = set(self.regions) - set(materials)
        if missing:
            raise InputError(f"no material for region(s) {sorted(missing)}")
        # the vector basis gives the DOF numbering and locations only (the matrices are assembled on scalar
        # bases): one quadrature point, not the 64 per hexahedron its values would take at the stiffness's order
        self.basis = skfem.Basis(self.mesh, self.element, intorder=1)
        self.ndof = self.basis.N
        self.nodes = self.basis.doflocs[:, 0::3].T.copy()  # (n_nodes, 3)
        self._Khat: dict[str, sp.csr_matrix] = {}
        self._Mhat: dict[str, sp.csr_matrix] = {}
        self.materials: dict[str, Material] = {}
        for r, mat in materials.items():
            self.set_material(r, mat)

    # -- assembly -----------------------------------------------------------------------
    def _region_basis(self, region: str, intorder: int) -> skfem.Basis:
        return skfem.Basis(self.mesh, self.element, elements=self.regions[region], intorder=intorder)

    def _scalar_basis(self, region: str, intorder: int) -> skfem.Basis:
        return skfem.Basis(self.mesh, self.element.elem, elements=self.regions[region], intorder=intorder)

    def set_material(self, region: str, material: Material) -> None:
        """Give ``region`` a material; re-assembles only when ν changes (or first time)."""
        if region not in self.regions:
            raise InputError(f"unknown region {region!r}; the mesh has regions {sorted(self.regions)}")
        old = self.materials.get(region)
        if old is None or old.nu != material.nu:
            lam, mu = material.lame_unit()
            K, M = element_matrices(self._scalar_basis(region, self._iK), lam, mu)
            self._Khat[region] = K
            if self._iM == self._iK:
                self._Mhat[region] = M
        if region not in self._Mhat:
            self._Mhat[region] = element_matrices(self._scalar_basis(region, self._iM), 0.0, 0.0)[1]
        self.materials[region] = material

    @property
    def K(self) -> sp.csr_matrix:
        return sum(m.E * self._Khat[r] for r, m in self.materials.items()).tocsr()

    @property
    def K_eta(self) -> sp.csr_matrix:
        """Σ η_r K_r: the imaginary part of the hysteretic stiffness."""
        return sum(m.eta * m.E * self._Khat[r] for r, m in self.materials.items()).tocsr()

    def uniform_eta(self) -> float | None:
        """The loss factor if every region has the same one (then K_η = ηK), else None."""
        etas = {m.eta for m in self.materials.values()}
        return etas.pop() if len(etas) == 1 else None

    @property
    def M(self) -> sp.csr_matrix:
        return self.region_mass()

    def region_mass(self, regions=None) -> sp.csr_matrix:
        regions = list(self.materials) if regions is None else regions
        return sum(self.materials[r].rho * self._Mhat[r] for r in regions).tocsr()

    def mass(self, regions=None) -> float:
        """Total mass [kg] (of the given regions): 1ᵀM1 per direction."""
        ones = np.zeros(self.ndof)
        ones[0::3] = 1.0
        return float(ones @ (self.region_mass(regions) @ ones))

    # -- node sets and loads ------------------------------------------------------------
    @staticmethod
    def dofs_of(nodes) -> np.ndarray:
        nodes = np.asarray(nodes, int)
        return (3 * nodes[:, None] + np.arange(3)).ravel()

    def nodes_where(self, predicate: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
        """FE nodes (incl. P2/hex2 mid-side nodes) whose coordinates satisfy ``predicate(x, y, z)``."""
        x, y, z = self.nodes.T
        return np.flatnonzero(np.asarray(predicate(x, y, z), bool))

    def nodes_at(self, points, tol: float | None = None) -> np.ndarray:
        """FE node indices at given coordinates (e.g. a partner's node list); error if any is off-mesh."""

        points = np.atleast_2d(np.asarray(points, float))
        tol = tol if tol is not None else 1e-6 * self.size
        dist, idx = cKDTree(self.nodes).query(points)
        bad = np.flatnonzero(dist > tol)
        if len(bad):
            raise InputError(f"{len(bad)} point(s) are not nodes of the mesh (first {points[bad[0]]}, "
                             f"nearest node {dist[bad[0]]:.3g} m away, tolerance {tol:.3g} m)")
        return idx

    def node_set(self, name: str) -> np.ndarray:
        """FE nodes of a named vertex set of the mesh (plus mid-side nodes on its faces for P2)."""
        if name not in self.vertex_sets:
            raise InputError(f"unknown node set {name!r}; the mesh has {sorted(self.vertex_sets) or 'none'}")
        verts = self.vertex_sets[name]
        if self.order == 1:
            return np.asarray(verts, int)
        # P2/hex2: add the higher-order nodes of every facet whose vertices are all in the set
        inset = np.zeros(self.mesh.nvertices, bool)
        inset[verts] = True
        facets = np.flatnonzero(inset[self.mesh.facets].all(axis=0))
        dofs = self.basis.get_dofs(facets=facets).all()
        return np.unique(np.concatenate([np.asarray(verts, int), dofs[dofs % 3 == 0] // 3]))

    @property
    def size(self) -> float:
        """Bounding-box diagonal [m]."""
        return float(np.linalg.norm(self.nodes.max(0) - self.nodes.min(0)))

    def traction_load(self, facet_predicate, traction) -> np.ndarray:
        """Consistent nodal forces of a uniform surface traction [Pa] on the boundary facets whose
        midpoints satisfy ``facet_predicate(x, y, z)``."""
        traction = np.asarray(traction, float)
        facets = self.mesh.facets_satisfying(lambda x: facet_predicate(*x), boundaries_only=True)
        if len(facets) == 0:
            raise InputError("traction load: no boundary facet satisfies the selection")
        fb = skfem.FacetBasis(self.mesh, self.element, facets=facets, intorder=2 * self.order)

        @skfem.LinearForm
        def surface_traction(v, _):
            return sum(traction[i] * v[i] for i in range(3))

        return surface_traction.assemble(fb)
