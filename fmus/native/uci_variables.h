/* The value-reference layout of a UCI component FMU and the rubber-variants rule.
 * Generated from fmus/variables.py (fmus.variables.c_header) - do not edit: the FMU build and the tests
 * compare this file with what that module writes. */
#ifndef UCI_VARIABLES_H
#define UCI_VARIABLES_H

enum {
    UCI_VR_FREQUENCY = 0,
    UCI_VR_FREQUENCY_ECHO = 1,
    UCI_VR_TIME_IS_FREQUENCY = 2,
    UCI_VR_STATUS_MESSAGE = 3,
    UCI_VR_N_INTERFACES = 4,
    UCI_VR_N_LOADS = 5,
    UCI_VR_LOAD_CASE = 6,
    UCI_VR_FREQUENCY_MIN = 7,
    UCI_VR_FREQUENCY_MAX = 8,
    UCI_HEAD = 9
};
#define UCI_HEAD_NAMES {"frequency", "frequency_echo", "time_is_frequency", "status_message", "n_interfaces", "n_loads", "load_case", "frequency_min", "frequency_max"}

/* per interface: its name, reference point (3) and axes (3 x 3, row-major) */
enum { UCI_IFACE_NAME = 0, UCI_IFACE_REF = 1, UCI_IFACE_AXES = 4, UCI_IFACE_STRIDE = 13 };

/* the first value reference of each block after the head, in order; count: all variables */
typedef struct {
    int tunables;
    int D;
    int T;
    int u;
    int F;
    int interfaces;
    int loads;
    int variants;
    int count;
} UciLayout;

/* n DOFs, nt tunables, ni interfaces, nl load cases, v = 1 with a bushing's rubber_variants */
static inline void uci_layout(UciLayout *L, int n, int nt, int ni, int nl, int v) {
    int vr = UCI_HEAD;
    L->tunables = vr;
    vr += nt;
    L->D = vr;
    vr += 2 * n * n;
    L->T = vr;
    vr += 2 * n;
    L->u = vr;
    vr += 2 * n;
    L->F = vr;
    vr += 2 * n;
    L->interfaces = vr;
    vr += ni * UCI_IFACE_STRIDE;
    L->loads = vr;
    vr += nl;
    L->variants = vr;
    vr += v;
    L->count = vr;
}

/* a line's spectral D is used only within this of its direct solve (relative to the largest entry), checked
   at the first shear modulus and again at any |G|/K below UCI_SPECTRAL_RECHECK times the smallest checked */
#define UCI_SPECTRAL_TOLERANCE 1e-09
#define UCI_SPECTRAL_RECHECK 0.25

#endif
