"""``uci show``: the scene of a system as placed — its reference points are the coupling's, a misplaced
bushing shows its gap, every component is drawn (a surface, or a glyph where it has no mesh), the files are
written all or nothing, and bad input is one message with nothing written."""
import json

import numpy as np
import pytest

from orchestrator.cli import main

from suspension_rig import COARSE


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    d = tmp_path_factory.mktemp("show")
    p = d / "coarse.toml"
    p.write_text(COARSE.format(start=1.0))
    return p


def test_the_scene_places_every_reference_point_where_the_coupling_does(coarse, tmp_path):
    from orchestrator.model import build_system

    out = tmp_path / "view"
    assert main(["show", str(coarse), "--out", str(out), "--no-progress"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["provenance.json", "scene.json", "system_view.html",
                                                       "view_iso.png", "view_side.png", "view_top.png"]
    scene = json.loads((out / "scene.json").read_text())
    with build_system(str(coarse), progress=False) as m:
        cp = m.coupling
        for name, comp in cp.components.items():
            pl = cp.placements[name]
            for i in comp.interfaces:
                got = scene["interfaces"][f"{name}.{i.name}"]
                assert np.abs(np.array(got["point"]) - (pl.position + pl.R @ i.ref_point)).max() < 1e-9
                # the axes the coupling turns the interface DOFs with (T_c = (R axes)ᵀ per block)
                assert np.abs(np.array(got["axes"]) - pl.R @ i.axes).max() < 1e-12
    assert all(c["gap_m"] < 1e-9 for c in scene["connections"]) and len(scene["connections"]) == 4
    # bushing 2 turned +90° about y: its axis (local z) is global x; its surface lies around eye 2
    b2 = np.array(scene["components"]["bushing2"]["points"])
    assert np.ptp(b2[:, 0]) == pytest.approx(0.060) and np.allclose(b2.mean(axis=0), [0.0, 0.4, 0.0], atol=1e-12)
    # the loads act on the knuckle face, along x and y
    loads = {ld["name"]: ld for ld in scene["loads"]}
    assert loads["x"]["direction"] == [1.0, 0.0, 0.0] and loads["y"]["direction"] == [0.0, 1.0, 0.0]
    assert loads["x"]["point"][0] == pytest.approx(0.4275)
    html = (out / "system_view.html").read_text()
    assert "Plotly.newPlot" in html and 'src="http' not in html  # plotly.js inlined: the page opens offline


def test_a_misplaced_bushing_shows_its_gap(coarse, tmp_path, capsys):
    """A bushing 25 mm off its eye: uci run refuses the system, uci show draws it and names the gap."""
    text = coarse.read_text().replace("position = [0.0, 0.4, 0.0]", "position = [0.0, 0.425, 0.0]")
    assert text != coarse.read_text()
    bad = tmp_path / "misplaced.toml"
    bad.write_text(text)
    assert main(["run", str(bad), "--out", str(tmp_path / "run"), "--no-progress"]) == 2
    assert "reference points differ" in capsys.readouterr().err
    assert main(["show", str(bad), "--out", str(tmp_path / "v"), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "bushing2" in printed and "0.025 m apart" in printed
    scene = json.loads((tmp_path / "v" / "scene.json").read_text())
    gaps = {(c["a"], c["b"]): c["gap_m"] for c in scene["connections"]}
    assert gaps[("arm.eye2", "bushing2.outer")] == pytest.approx(0.025, abs=1e-12)
    assert gaps[("bushing2.inner", "car.mount2")] == pytest.approx(0.025, abs=1e-12)
    assert gaps[("arm.eye1", "bushing1.outer")] < 1e-12


def test_a_component_without_a_mesh_is_a_glyph_at_its_interfaces(tmp_path):
    """A component file (matrices, no mesh) is drawn at its interfaces' reference points."""
    from components.formats import save_component
    from components.reduction import from_matrices

    K = np.diag([2e6, 3e6, 4e6, 5e6, 6e6, 7e6]) * 1.0
    part = from_matrices("spring", K, np.eye(6), [{"name": "a", "ref_point": [0.1, 0.2, 0.3]}], eta=0.01,
                         loads={"push": np.eye(6)[0]})
    save_component(part, tmp_path / "spring.npz")
    place = 'placement = { position = [1.0, 0.0, 0.0], angles_deg = [0.0, 0.0, 90.0] }'
    (tmp_path / "s.toml").write_text(
        'name = "two"\nreceiver = "t"\nconnections = [["s.a", "t.a"]]\n[frequencies]\nstart = 1.0\nstop = 10.0\n'
        f'step = 1.0\n[components.s]\nfile = "{tmp_path / "spring.npz"}"\n{place}\n'
        f'[components.t]\nfile = "{tmp_path / "spring.npz"}"\n{place}\n'
        '[[loads]]\nname = "push"\ncomponent = "s"\ncase = "push"\n')
    from orchestrator.scene import system_scene

    scene = system_scene(str(tmp_path / "s.toml"), progress=False)
    s = scene["components"]["s"]
    assert s["glyph"] and np.allclose(s["points"], [[1.0 - 0.2, 0.1, 0.3]], atol=1e-12)
    assert scene["loads"][0]["direction"] is None  # a matrix component does not say where its load acts
    from orchestrator.scene import draw_views

    assert draw_views(scene, str(tmp_path)) == ["view_iso.png", "view_top.png", "view_side.png"]


def test_bad_show_requests_write_nothing(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["show", str(tmp_path / "none.toml"), "--out", str(out), "--no-progress"]) == 2
    assert "none.toml" in capsys.readouterr().err and not out.exists()
    p = tmp_path / "s.toml"
    p.write_text(COARSE.format(start=1.0).replace('model = "link_arm"', 'model = "link_arms"'))
    assert main(["show", str(p), "--out", str(out), "--no-progress"]) == 2
    assert "link_arms" in capsys.readouterr().err and not out.exists()


def test_the_deflection_shape_moves_each_interface_as_the_coupled_rigid_body(coarse, tmp_path):
    """uci show --frequency: the arm's mesh displacement recovered from its reduced coordinates (Eq 4.8/4.9)
    equals, at its interface nodes, the rigid-body motion of the coupled interface DOFs (1e-9); the files
    are written; a frequency outside the system's lines or an unknown load is refused with nothing written."""
    from components.fe.interfaces import rigid_modes
    from components.parts import link_arm
    from orchestrator.scene import deflection
    from orchestrator.system import load_system

    spec = load_system(str(coarse))
    shape = deflection(spec, 103.0, "x", progress=False)
    arm = shape["components"]["arm"]
    sub, _ = link_arm.substructure(spec.components["arm"].parameters, "arm")
    R = spec.components["arm"].placement.R
    where = {int(v): k for k, v in enumerate(arm["nodes"])}
    for i, iface in enumerate(sub.interfaces):
        common = [int(n) for n in iface.nodes if int(n) in where]
        assert len(common) > 10
        local = rigid_modes(sub.model.nodes[common], iface.ref_point, iface.axes) @ arm["q_b"][6 * i:6 * i + 6]
        expected = local.reshape(-1, 3) @ R.T
        got = arm["displacement"][[where[n] for n in common]]
        assert np.abs(got - expected).max() <= 1e-9 * np.abs(expected).max(), iface.name
    assert not arm["rigid"] and shape["components"]["bushing1"]["rigid"]
    out = tmp_path / "ods"
    assert main(["show", str(coarse), "--out", str(out), "--frequency", "103", "--no-progress"]) == 0
    assert {"ods.h5", "ods_iso.png", "ods.gif"} <= {p.name for p in out.iterdir()}
    for bad, message in ((["--frequency", "900"], "outside the system's lines 1–498 Hz"),
                         (["--frequency", "100", "--load", "z"], "--load 'z': the system's loads are x, y")):
        assert main(["show", str(coarse), "--out", str(tmp_path / "bad"), "--no-progress", *bad]) == 2
        assert not (tmp_path / "bad").exists()


def test_the_modes_of_a_part_are_its_reductions_modes_with_its_interfaces_held(coarse, tmp_path, capsys):
    """uci modes: the frequencies are the cached reduction's inner modes (1e-9), each shape vanishes at the
    interface nodes (fixed-interface modes) and not elsewhere; a part without a mesh or an unknown one is one
    message with nothing written."""
    import csv

    from orchestrator.registry import make_builtin
    from orchestrator.scene import fixed_interface_modes
    from orchestrator.system import load_system

    spec = load_system(str(coarse))
    m = fixed_interface_modes(spec, "arm", 4)
    cached = make_builtin("link_arm", spec.components["arm"].parameters, "arm")
    f_cached = np.sqrt(cached.omega2[:4]) / (2 * np.pi)
    assert np.allclose(m["frequency_hz"], f_cached, rtol=1e-9)
    held = np.isin(m["vertices"], np.concatenate(m["interface_nodes"]))
    assert held.sum() > 20
    for shape in m["shapes"]:
        assert np.abs(shape[held]).max() <= 1e-12 * np.abs(shape).max()
    assert main(["modes", str(coarse), "arm", "--count", "4", "--out", str(tmp_path / "m")]) == 0
    rows = list(csv.reader(open(tmp_path / "m" / "modes.csv")))
    assert rows[0] == ["mode", "frequency_hz"] and np.allclose([float(r[1]) for r in rows[1:]], f_cached, rtol=1e-5)
    for comp, message in (("bushing1", "no FE mesh to show its modes on"), ("wheel", "component 'wheel': the system has")):
        assert main(["modes", str(coarse), comp, "--out", str(tmp_path / "bad")]) == 2
        assert message in capsys.readouterr().err and not (tmp_path / "bad").exists()


def test_a_system_of_fmus_is_drawn_from_the_surfaces_they_carry(coarse, tmp_path):
    """uci build puts a light surface of each built-in part into its FMU (≤ 20 000 triangles): uci show
    --fmus draws the same scene as the in-process parts, and an FMU without one is a glyph."""
    import zipfile

    from fmus.resource import VIEW_TRIANGLES, view_surface

    fmus = tmp_path / "fmus"
    assert main(["build", "--system", str(coarse), "--out", str(fmus), "--no-progress"]) == 0
    for n in ("arm", "bushing1", "bushing2", "car"):
        pts, tri = view_surface(str(fmus / f"{n}.fmu"))
        assert 0 < len(tri) <= VIEW_TRIANGLES and tri.max() < len(pts)
        assert (fmus / f"{n}.fmu").stat().st_size < 2 * 2**20  # the view adds ~0.1 MB at most here
    assert main(["show", str(coarse), "--fmus", str(fmus), "--out", str(tmp_path / "f"), "--no-progress"]) == 0
    assert main(["show", str(coarse), "--out", str(tmp_path / "p"), "--no-progress"]) == 0
    f, p = (json.loads((tmp_path / d / "scene.json").read_text()) for d in ("f", "p"))
    for n in p["components"]:
        assert f["components"][n]["kind"] == "fmu" and not f["components"][n]["glyph"]
        assert np.allclose(f["components"][n]["points"], p["components"][n]["points"], rtol=0, atol=1e-12)
    assert f["interfaces"] == p["interfaces"]
    # an FMU without a readable view (here: no resource at all) gives none, and is drawn at its interfaces
    bare = tmp_path / "bare.fmu"
    with zipfile.ZipFile(fmus / "arm.fmu") as z, zipfile.ZipFile(bare, "w") as w:
        for i in z.infolist():
            if i.filename != "resources/component.res":
                w.writestr(i, z.read(i))
    assert view_surface(str(bare)) is None


def test_tunables_in_the_system_file_are_not_geometry(coarse, tmp_path):
    """A system file that tunes a built-in part (the arm's loss_scale, a bushing's rubber) is drawn, and its
    deflection shape is the tuned system's: the arm's interface motion equals the coupled solve's."""
    from orchestrator.model import build_system
    from orchestrator.scene import deflection
    from orchestrator.system import load_system

    text = coarse.read_text().replace("parameters = { mesh_size = 0.02 }", "parameters = { mesh_size = 0.02, loss_scale = 3.0 }")
    text = text.replace("start = 1.0\nstop = 500.0", "start = 103.0\nstop = 103.0")
    assert text.count("loss_scale = 3.0") == 1 and "stop = 103.0" in text
    tuned = tmp_path / "tuned.toml"
    tuned.write_text(text)
    assert main(["show", str(tuned), "--out", str(tmp_path / "v"), "--no-progress"]) == 0
    shape = deflection(load_system(str(tuned)), 103.0, "x", progress=False)
    with build_system(str(tuned), progress=False) as m:
        U = m.evaluate().response.motion("arm")[0, :, 0]
    from components.coupling import interface_transform

    pl = m.placements["arm"]
    q_b = interface_transform(m.components["arm"].interfaces, pl.R) @ U
    assert np.abs(shape["components"]["arm"]["q_b"] - q_b).max() <= 1e-8 * np.abs(q_b).max()
