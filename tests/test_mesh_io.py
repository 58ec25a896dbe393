"""Partner meshes through meshio (.msh from gmsh, Abaqus .inp, Nastran .bdf) with named sets."""
import numpy as np
import pytest

from components.errors import InputError
from components.fe import FEModel
from components.fe.interfaces import make_interface
from components.fe.materials import Material
from components.fe.mesh import box_union_mesh
from components.formats.mesh import read_mesh
from components.reduction import Substructure, craig_bampton

STEEL = Material("steel", E=210e9, nu=0.3, rho=7800.0)
L, B, H = 0.2, 0.04, 0.02


@pytest.fixture(scope="module")
def gmsh_file(tmp_path_factory):
    gmsh = pytest.importorskip("gmsh")
    path = tmp_path_factory.mktemp("msh") / "bar.msh"
    gmsh.initialize(["-nopopup"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("bar")
        vol = gmsh.model.occ.addBox(0, 0, 0, L, B, H)
        gmsh.model.occ.synchronize()
        gmsh.model.addPhysicalGroup(3, [vol], name="arm")
        ends = {}
        for dim, tag in gmsh.model.getBoundary([(3, vol)], oriented=False):
            x = gmsh.model.occ.getCenterOfMass(dim, tag)[0]
            if np.isclose(x, 0) or np.isclose(x, L):
                ends["end0" if np.isclose(x, 0) else "end1"] = tag
        for name, tag in ends.items():
            gmsh.model.addPhysicalGroup(2, [tag], name=name)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.012)
        gmsh.model.mesh.generate(3)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return path


def _check_partner_mesh(md, set_names):
    model = FEModel(md, STEEL, order=2)
    assert np.isclose(model.mass(), STEEL.rho * L * B * H, rtol=1e-10)
    ifaces = [make_interface(model, n, node_set=n) for n in set_names]
    for i in ifaces:
        x = model.nodes[i.nodes, 0]
        assert np.ptp(x) < 1e-9  # all on one end face
    red = craig_bampton(Substructure("bar", model, ifaces), "uci", modes=4)
    assert red.n_dofs == 12
    return model


def test_gmsh_msh_with_physical_groups(gmsh_file):
    md = read_mesh(gmsh_file)
    assert "arm" in md.regions and {"end0", "end1"} <= set(md.point_sets)
    _check_partner_mesh(md, ["end0", "end1"])


def test_abaqus_inp_and_nastran_bdf_roundtrip(tmp_path):
    import meshio
    import skfem

    tet = skfem.MeshTet.init_tensor(np.linspace(0, L, 6), np.linspace(0, B, 3), np.linspace(0, H, 2))
    p = tet.p.T
    sets = {"end0": np.flatnonzero(np.isclose(p[:, 0], 0)), "end1": np.flatnonzero(np.isclose(p[:, 0], L))}
    m = meshio.Mesh(p, [("tetra", tet.t.T)], point_sets=sets)
    inp = tmp_path / "bar.inp"
    meshio.write(inp, m)
    md = read_mesh(inp)
    assert {"end0", "end1"} <= set(md.point_sets)
    _check_partner_mesh(md, ["end0", "end1"])
    bdf = tmp_path / "bar.bdf"
    meshio.write(bdf, meshio.Mesh(p, [("tetra", tet.t.T)]))
    md = read_mesh(bdf)
    model = FEModel(md, STEEL, order=1)
    assert np.isclose(model.mass(), STEEL.rho * L * B * H)
    # no named sets in the Nastran file: select the interface by geometry instead
    make_interface(model, "end0", where=lambda x, y, z: np.isclose(x, 0))


def test_bad_mesh_files(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_mesh(tmp_path / "missing.msh")
    bad = tmp_path / "bad.msh"
    bad.write_text("$MeshFormat\ngarbage\n")
    with pytest.raises(InputError, match="bad.msh"):
        read_mesh(bad)


def test_box_union_mesh_regions_and_overlap():
    md = box_union_mesh([("a", (0, 0, 0), (1, 1, 1)), ("b", (1, 0, 0), (2, 1, 0.5))], 0.25)
    assert len(md.mesh.subdomains["a"]) == 64 and len(md.mesh.subdomains["b"]) == 32
    with pytest.raises(InputError, match="overlaps"):
        box_union_mesh([("a", (0, 0, 0), (1, 1, 1)), ("b", (0.5, 0, 0), (2, 1, 1))], 0.25)


def test_atomic_files_respect_the_umask(tmp_path):
    """Result files get the mode plain open() would give (0666 & ~umask), not mkstemp's 0600."""
    import os

    from components.formats.atomic import atomic_path

    old = os.umask(0o022)
    try:
        with atomic_path(tmp_path / "a.csv") as tmp:
            with open(tmp, "w") as fh:
                fh.write("x\n")
    finally:
        os.umask(old)
    assert (os.stat(tmp_path / "a.csv").st_mode & 0o777) == 0o644
    assert os.listdir(tmp_path) == ["a.csv"]
