"""``uci wrap INPUT --agreement FILE.toml --out PART.fmu``: a supplier's model as a conforming FMU."""
from ..supplier import wrap
from . import options


def add_parser(sub) -> None:
    w = sub.add_parser("wrap", help="turn a supplier's model (reduced matrices, D(f) table, measured FRFs) into a "
                                    "contract-conforming FMU, after its acceptance test")
    w.add_argument("input", help="K/M .npz, MatrixMarket .mtx, Nastran .op4 or DMIG (.pch/.bdf/.dat/.dmig), a D(f) "
                                 "table .csv/.h5, or UFF58 FRFs .uff/.unv")
    w.add_argument("--agreement", required=True, metavar="FILE.toml", help="the OEM's interface agreement")
    w.add_argument("--out", required=True, metavar="PART.fmu", help="the FMU to write (COMPONENT.fmu)")
    w.add_argument("--native", action="store_true", help="the C kind (no Python needed on the host)")
    w.add_argument("--mass", default=None, metavar="M.mtx", help="MatrixMarket input: the mass matrix")
    w.add_argument("--damping", default=None, metavar="K_eta.mtx",
                   help="MatrixMarket input: the structural damping matrix K_eta (D = K + iK_eta - w^2 M)")
    w.add_argument("--eta", type=options.nonnegative_float, default=None,
                   help="a uniform structural loss factor (K_eta = eta K) for matrices without their own")
    w.add_argument("--matrices", default=None, metavar="K,M[,K_ETA]",
                   help="OP4/DMIG: the matrix names (default KAA,MAA for OP4, KAAX,MAAX for DMIG)")
    w.add_argument("--map", default=None, metavar="MAP.csv", dest="dof_map",
                   help="which matrix row (columns interface,dof,row), Nastran DOF (interface,dof,grid,component) "
                        "or UFF node (interface,node) each interface DOF is")
    w.set_defaults(func=lambda a: wrap(a.input, a.agreement, a.out, a.native, a.mass, a.damping, a.eta,
                                       a.matrices, a.dof_map))
