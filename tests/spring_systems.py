"""Helper: a receiver spring driven with a fixed motion — systems whose power is known in closed form."""
import numpy as np

K_A = 1e15  # the loaded spring: near-rigid, so the motion it imposes does not depend on the receiver


def driven_spring(tmp_path, stiffness, eta: float, angles_deg=(0.0, 0.0, 0.0), name: str = "driven"):
    """A system file in ``tmp_path``: a near-rigid grounded spring ``a`` (η = 0.01), loaded by a unit force
    along x (load ``f``), in parallel with the receiver spring ``b`` of diagonal ``stiffness`` (six values,
    its own axes) and loss factor ``eta``, placed at ``angles_deg``; 10–100 Hz every 30 Hz. The motion
    U = F/(D_a + D_b) is independent of b to 1e-9, so P_b = ½ ω Im(D′_b,xx) |U|²."""
    from components.formats import save_component
    from components.reduction import from_matrices

    iface = [{"name": "p", "ref_point": [0.0, 0.0, 0.0]}]
    a = from_matrices("a", K_A * np.eye(6), 1e-6 * np.eye(6), iface, eta=0.01, loads={"f": np.eye(6)[0]})
    b = from_matrices("b", np.diag(np.asarray(stiffness, float)), 1e-6 * np.eye(6), iface, eta=eta)
    save_component(a, tmp_path / "a.npz")
    save_component(b, tmp_path / "b.npz")
    p = tmp_path / f"{name}.toml"
    p.write_text(f'name = "{name}"\nreceiver = "b"\nconnections = [["a.p", "b.p"]]\n'
                 "[frequencies]\nstart = 10.0\nstop = 100.0\nstep = 30.0\n"
                 '[components.a]\nfile = "a.npz"\n[components.b]\nfile = "b.npz"\n'
                 f"placement = {{ position = [0.0, 0.0, 0.0], angles_deg = {list(map(float, angles_deg))} }}\n"
                 '[[loads]]\nname = "f"\ncomponent = "a"\ncase = "f"\n')
    return p
