"""The variables of a component FMU: names, order (= value references), causality, units, descriptions.

One table serves both kinds of FMU — the pythonfmu slave registers it in this order (pythonfmu's value
reference is the registration index) and the native C code lays its values out by the same rule — and
the model description is written from it. Complex interface quantities use the contract's names
(:func:`components.contract.complex_names`): ``D_re[i,j]``, ``D_im[i,j]``, ``T_re[i]``, ``T_im[i]``,
inputs ``u_re[i]``, ``u_im[i]``, outputs ``F_re[i]``, ``F_im[i]`` (1-based, row-major, real parts first).

Order (value references from 0):

    frequency, frequency_echo, time_is_frequency, status_message, n_interfaces, n_loads, load_case,
    frequency_min, frequency_max, <tunables>, D_re…, D_im…, T_re…, T_im…, u_re…, u_im…, F_re…, F_im…,
    per interface k: interface_name[k], interface_ref[k,1..3], interface_axes[k,1..3,1..3]; load_name[k]…;
    rubber_variants (a bushing's Boolean, last)
"""
from __future__ import annotations

from dataclasses import dataclass

from components import evaluation
from components.contract import complex_names

FREQUENCY = "frequency"
FREQUENCY_ECHO = "frequency_echo"
TIME_IS_FREQUENCY = "time_is_frequency"
STATUS = "status_message"
LOAD_CASE = "load_case"
RUBBER_VARIANTS = "rubber_variants"  # a bushing's: per-line spectra for many rubbers on the same lines
N_LOADS = "n_loads"
N_INTERFACES = "n_interfaces"
FREQUENCY_MIN, FREQUENCY_MAX = "frequency_min", "frequency_max"
HEAD_NAMES = (FREQUENCY, FREQUENCY_ECHO, TIME_IS_FREQUENCY, STATUS, N_INTERFACES, N_LOADS, LOAD_CASE,
              FREQUENCY_MIN, FREQUENCY_MAX)  # value references 0 … 8, before the tunables
HEAD = len(HEAD_NAMES)
#: the blocks after the head, in value-reference order, and their sizes (n DOFs, nt tunables, ni interfaces,
#: nl load cases, v = 1 for a bushing's rubber_variants): what :func:`table` lays out and the native C code
#: reads from the header :func:`c_header` writes
BLOCKS = (("tunables", "nt"), ("D", "2 * n * n"), ("T", "2 * n"), ("u", "2 * n"), ("F", "2 * n"),
          ("interfaces", "ni * UCI_IFACE_STRIDE"), ("loads", "nl"), ("variants", "v"))
#: what the FMU was built with (counts, declared range, interface geometry, names): constants, not
#: parameters — FMI 2.0 lets a host set a fixed parameter before initialisation, and these cannot change
CONSTANT = ("local", "constant")

#: FMI unit name → base-unit exponents (kg, m, s, rad)
UNITS = {"Hz": {"s": -1}, "m": {"m": 1}, "rad": {"rad": 1}, "N": {"kg": 1, "m": 1, "s": -2},
         "N.m": {"kg": 1, "m": 2, "s": -2}, "N/m": {"kg": 1, "s": -2}, "N/rad": {"kg": 1, "m": 1, "s": -2, "rad": -1},
         "N.m/m": {"kg": 1, "m": 1, "s": -2}, "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
         "Pa": {"kg": 1, "m": -1, "s": -2}, "s": {"s": 1}, "kg/m3": {"kg": 1, "m": -3}, "1": {}}
TUNABLE_UNITS = {"loss_scale": "1", "rubber.G": "Pa", "rubber.eta": "1", "rubber.G0": "Pa", "rubber.Ginf": "Pa",
                 "rubber.tau": "s", "rubber.alpha": "1", "rubber.bulk": "Pa", "rubber.rho": "kg/m3"}
TUNABLE_HELP = {"loss_scale": "factor on the component's damping, ≥ 0 (the imaginary part of its stiffness; for a "
                              "bushing the rubber's loss modulus)",
                "rubber.G": "rubber shear modulus G (constant-loss model) [Pa]",
                "rubber.eta": "rubber loss factor η (constant-loss model)",
                "rubber.G0": "rubber static shear modulus G0 (fractional Zener) [Pa]",
                "rubber.Ginf": "rubber high-frequency shear modulus G∞ ≥ G0 (fractional Zener) [Pa]",
                "rubber.tau": "rubber relaxation time τ (fractional Zener) [s]",
                "rubber.alpha": "rubber fractional order 0 < α < 1 (fractional Zener)",
                "rubber.bulk": "rubber bulk modulus K [Pa]", "rubber.rho": "rubber density ρ [kg/m³]"}
CONVENTIONS = ("UCI component (undeformed coupling interfaces): every interface moves as a rigid body with six DOFs "
               "[ux, uy, uz, rx, ry, rz] about its reference point, in its interface axes (columns of interface_axes: "
               "the local x, y, z axes in the component frame); SI units; time dependence exp(+i omega t). For the "
               "input frequency [Hz] the outputs D (interface dynamic stiffness) and T (internal loads of the "
               "selected load case) satisfy F = D U + T (F: forces/moments the surroundings apply to the component "
               "at its interfaces, U: interface motion); D = D^T, Im D >= 0 for a passive component. With "
               "time_is_frequency = true (the default) the communication time is the frequency: a time sweep - the "
               "default experiment - is a frequency sweep.")


@dataclass(frozen=True)
class Var:
    name: str
    type: str  # Real | Integer | Boolean | String
    causality: str
    variability: str
    start: object = None
    unit: str | None = None
    description: str | None = None
    initial: str | None = None
    min: float | None = None
    max: float | None = None


def load_name(k: int) -> str:
    return f"load_name[{k + 1}]"


def interface_name(k: int) -> str:
    return f"interface_name[{k + 1}]"


def interface_ref(k: int, c: int) -> str:
    return f"interface_ref[{k + 1},{c + 1}]"


def interface_axes(k: int, r: int, c: int) -> str:
    return f"interface_axes[{k + 1},{r + 1},{c + 1}]"


def interface_metadata_names(k: int) -> list[str]:
    """Name, reference point and axes variables of interface k (0-based)."""
    return ([interface_name(k)] + [interface_ref(k, c) for c in range(3)]
            + [interface_axes(k, r, c) for r in range(3) for c in range(3)])


def flat(symbol: str, n: int, matrix: bool) -> list[str]:
    """Real parts then imaginary parts: the order of the FMU's value references."""
    re, im = complex_names(symbol, n, matrix)
    return re + im


def outputs(n: int) -> list[str]:
    """D and T outputs and the frequency echo: what one frequency line reads."""
    return flat("D", n, True) + flat("T", n, False) + [FREQUENCY_ECHO]


def settable(v: Var) -> bool:
    """Whether a host may set the variable: inputs and parameters (constants and outputs never)."""
    return v.causality in ("input", "parameter")


def is_signal(name: str) -> bool:
    """Inputs/outputs an SSP system exposes as connectors: frequency, its echo, D and T."""
    return name in (FREQUENCY, FREQUENCY_ECHO) or name.startswith(("D_re[", "D_im[", "T_re[", "T_im["))


def _dof_unit(i: int, kind: str) -> str:
    rot = i % 6 >= 3
    return {"u": "rad" if rot else "m", "F": "N.m" if rot else "N"}[kind]


def stiffness_unit(i: int, j: int) -> str:
    """The unit of D[i, j] (0-based interface DOFs): N/m, N/rad, N.m/m or N.m/rad."""
    return {(False, False): "N/m", (False, True): "N/rad", (True, False): "N.m/m", (True, True): "N.m/rad"}[
        (i % 6 >= 3, j % 6 >= 3)]


FORCE_NAMES = ("fx", "fy", "fz", "mx", "my", "mz")  # the force/moment of each interface DOF
MOTION_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")


def _force(interfaces, i: int) -> str:
    return f"{interfaces[i // 6][0]}.{FORCE_NAMES[i % 6]}"


def _motion(interfaces, j: int) -> str:
    return f"{interfaces[j // 6][0]}.{MOTION_NAMES[j % 6]}"


def table(n: int, interfaces, loads, tunables: dict, f_range, variants: bool = False) -> list[Var]:
    """The FMU's variables in value-reference order (module docstring). ``interfaces``: [(name, ref (3,),
    axes (3, 3))]; ``loads``: load-case names; ``tunables``: {name: start value}; ``f_range``: the declared
    validity (Hz); ``variants``: a bushing's :data:`RUBBER_VARIANTS` switch, last."""
    dof = "DOF order per interface [ux, uy, uz, rx, ry, rz], interface axes"
    out = "output", "continuous"
    v = [Var(FREQUENCY, "Real", "input", "continuous", float(f_range[0]), "Hz",
             f"frequency [Hz] of the outputs; declared validity {f_range[0]:g} … {f_range[1]:g} Hz", min=0.0),
         Var(FREQUENCY_ECHO, "Real", *out, None, "Hz", "the frequency the outputs belong to", "calculated"),
         Var(TIME_IS_FREQUENCY, "Boolean", "parameter", "fixed", True, None,
             "use the communication time as the frequency: a plain simulation of the default experiment is the "
             "spectrum (default true; false to drive the frequency input across steps)"),
         Var(STATUS, "String", "output", "discrete", None, None,
             "why the last parameter value was refused or a line could not be computed (empty: none)", "calculated"),
         Var(N_INTERFACES, "Integer", *CONSTANT, len(interfaces), None, "number of interfaces (6 DOFs each)"),
         Var(N_LOADS, "Integer", *CONSTANT, len(loads), None, "number of internal load cases"),
         Var(LOAD_CASE, "Integer", "parameter", "tunable", 1, None,
             "internal load case whose T is output (1-based; see load_name[k])"),
         Var(FREQUENCY_MIN, "Real", *CONSTANT, float(f_range[0]), "Hz",
             "lowest frequency of the declared validity range"),
         Var(FREQUENCY_MAX, "Real", *CONSTANT, float(f_range[1]), "Hz",
             "highest frequency of the declared validity range (a reduction's truncation, a table's last line)")]
    for name, value in tunables.items():
        v.append(Var(name, "Real", "parameter", "tunable", float(value), TUNABLE_UNITS.get(name, "1"),
                     TUNABLE_HELP.get(name, "tunable parameter")))
    for part, what in (("re", "real"), ("im", "imaginary")):
        for i in range(n):
            for j in range(n):
                v.append(Var(f"D_{part}[{i + 1},{j + 1}]", "Real", *out, None, stiffness_unit(i, j),
                             f"{what} part of D(f): {_force(interfaces, i)} per {_motion(interfaces, j)} "
                             f"[{stiffness_unit(i, j)}] (row {i + 1}, column {j + 1}); F = D U + T, {dof}",
                             "calculated"))
    for part, what in (("re", "real"), ("im", "imaginary")):
        for i in range(n):
            v.append(Var(f"T_{part}[{i + 1}]", "Real", *out, None, _dof_unit(i, "F"),
                         f"{what} part of the internal load T(f) of the selected load case: {_force(interfaces, i)} "
                         f"[{_dof_unit(i, 'F')}] (DOF {i + 1}); {dof}", "calculated"))
    for part, what in (("re", "real"), ("im", "imaginary")):
        for i in range(n):
            v.append(Var(f"u_{part}[{i + 1}]", "Real", "input", "continuous", 0.0, _dof_unit(i, "u"),
                         f"{what} part of the interface motion U: {_motion(interfaces, i)} [{_dof_unit(i, 'u')}] "
                         f"(DOF {i + 1}; for signal-based masters); {dof}"))
    for part, what in (("re", "real"), ("im", "imaginary")):
        for i in range(n):
            v.append(Var(f"F_{part}[{i + 1}]", "Real", *out, None, _dof_unit(i, "F"),
                         f"{what} part of F = D u + T: {_force(interfaces, i)} [{_dof_unit(i, 'F')}] (DOF {i + 1}); "
                         f"{dof}", "calculated"))
    for k, (name, ref, axes) in enumerate(interfaces):
        v.append(Var(interface_name(k), "String", *CONSTANT, str(name), None, f"name of interface {k + 1}"))
        for c in range(3):
            v.append(Var(interface_ref(k, c), "Real", *CONSTANT, float(ref[c]), "m",
                         f"reference point of interface {k + 1}, coordinate {'xyz'[c]} in the component frame"))
        for r in range(3):
            for c in range(3):
                v.append(Var(interface_axes(k, r, c), "Real", *CONSTANT, float(axes[r][c]), "1",
                             f"axes of interface {k + 1}: component-frame coordinate {'xyz'[r]} of its local "
                             f"{'xyz'[c]} axis (column {c + 1} = local axis {c + 1})"))
    for k, name in enumerate(loads):
        v.append(Var(load_name(k), "String", *CONSTANT, str(name), None,
                     f"name of internal load case {k + 1} (load_case = {k + 1})"))
    if variants:
        v.append(Var(RUBBER_VARIANTS, "Boolean", "parameter", "tunable", False, None,
                     "true while many rubbers (rubber.* shear parameters, loss_scale) are evaluated on the same lines: "
                     "each line's harmonics are diagonalised once for the bulk modulus and density set when it is "
                     "switched on (another K or rho: the direct solve; up to 4096 lines kept), so a further shear "
                     "modulus costs a sum instead of an r x r solve; equal to the direct solve to ~1e-12 (each line "
                     "is checked against it, again for a much softer rubber, and keeps the direct solve where they "
                     "differ by more than 1e-9); false: the direct solve per line"))
    return v


def layout(n: int, nt: int, ni: int, nl: int, v: int) -> dict[str, int]:
    """The first value reference of every block of :data:`BLOCKS` (and ``count``: all variables)."""
    env = {"n": n, "nt": nt, "ni": ni, "nl": nl, "v": v, "UCI_IFACE_STRIDE": len(interface_metadata_names(0))}
    out, vr = {}, HEAD
    for name, size in BLOCKS:
        out[name] = vr
        vr += eval(size, {}, env)  # the expressions of BLOCKS: arithmetic on these names only
    out["count"] = vr
    return out


def c_header() -> str:
    """``fmus/native/uci_variables.h``: the value-reference layout of :func:`table` and the rubber-variants
    rule (:data:`components.evaluation.SPECTRAL_TOLERANCE`) for the native C code — generated from this
    module, compared with the shipped header by the build and by the tests."""

    iface = interface_metadata_names(0)
    head = ",\n".join(f"    UCI_VR_{name.upper()} = {vr}" for vr, name in enumerate(HEAD_NAMES))
    names = ", ".join(f'"{name}"' for name in HEAD_NAMES)
    fields = "".join(f"    int {name};\n" for name, _ in BLOCKS)
    steps = "".join(f"    L->{name} = vr;\n    vr += {size};\n" for name, size in BLOCKS)
    return f"""/* The value-reference layout of a UCI component FMU and the rubber-variants rule.
 * Generated from fmus/variables.py (fmus.variables.c_header) - do not edit: the FMU build and the tests
 * compare this file with what that module writes. */
#ifndef UCI_VARIABLES_H
#define UCI_VARIABLES_H

enum {{
{head},
    UCI_HEAD = {HEAD}
}};
#define UCI_HEAD_NAMES {{{names}}}

/* per interface: its name, reference point (3) and axes (3 x 3, row-major) */
enum {{ UCI_IFACE_NAME = 0, UCI_IFACE_REF = 1, UCI_IFACE_AXES = 4, UCI_IFACE_STRIDE = {len(iface)} }};

/* the first value reference of each block after the head, in order; count: all variables */
typedef struct {{
{fields}    int count;
}} UciLayout;

/* n DOFs, nt tunables, ni interfaces, nl load cases, v = 1 with a bushing's rubber_variants */
static inline void uci_layout(UciLayout *L, int n, int nt, int ni, int nl, int v) {{
    int vr = UCI_HEAD;
{steps}    L->count = vr;
}}

/* a line's spectral D is used only within this of its direct solve (relative to the largest entry), checked
   at the first shear modulus and again at any |G|/K below UCI_SPECTRAL_RECHECK times the smallest checked */
#define UCI_SPECTRAL_TOLERANCE {evaluation.SPECTRAL_TOLERANCE!r}
#define UCI_SPECTRAL_RECHECK {evaluation.SPECTRAL_RECHECK!r}

#endif
"""
