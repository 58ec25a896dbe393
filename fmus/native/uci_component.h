/* A UCI component in C99: what every kind shares, and the kinds an FMU can carry (the native FMU's core).
 *
 * One module per kind, as the pythonfmu runtime has one class per kind (fmus/runtime.py: Reduced, Bushing,
 * Table) and the kernels follow components/evaluation.py operation by operation:
 *   uci_reduced.c  the reduced block form of thesis Eq 4.10 condensed to D, T (Eq 5.1);
 *   uci_bushing.c  the reduced rubber bushing with the rubber models (constant loss, fractional Zener, DMA
 *                  table) and the rubber-variants shortcut (per-line spectra);
 *   uci_table.c    D(f), T(f) tables interpolated linearly.
 * A change to a kernel in components/evaluation.py is mirrored in its module here (the tests compare the
 * three runtimes line by line). Conventions: SI units, DOFs [ux, uy, uz, rx, ry, rz] per interface, time
 * dependence exp(+i omega t), F = D U + T.
 */
#ifndef UCI_COMPONENT_H
#define UCI_COMPONENT_H

#include "uci_linalg.h"
#include "uci_prefix.h"
#include "uci_resource.h"

struct UciComponent;

/* what a kind provides; a kind keeps its own state in UciComponent.state */
typedef struct {
    const char *name; /* the resource's "kind" record */
    /* make c->state from the resource (c's shared fields are set); 0 ok, otherwise msg */
    int (*init)(struct UciComponent *c, const UciResource *res, char *msg);
    void (*free)(struct UciComponent *c);
    /* why the tunable values trial (c->n_tun) are inadmissible: msg, NULL: admissible */
    const char *(*problem)(const struct UciComponent *c, const double *trial, char *msg);
    void (*applied)(struct UciComponent *c); /* after a tunable changed (NULL: nothing to do) */
    /* one frequency line f >= 0: D (n*n, row-major), T (n); 0 ok, otherwise msg */
    int (*line)(struct UciComponent *c, double f, cplx *D, cplx *T, char *msg);
    /* rubber variants on (1) or off (0); NULL: the kind has none */
    int (*set_variants)(struct UciComponent *c, int on, char *msg);
} UciKind;

typedef struct UciComponent {
    const UciKind *kind;
    int n, n_if, n_loads, n_tun;
    double f_lo, f_hi;
    char **tun_names, **load_names, **iface_names;
    double *tun_values;
    const double *iface_ref, *iface_axes;
    int load;     /* current load case, -1: none */
    int variants; /* rubber variants on (a bushing) */
    void *state;  /* the kind's */
} UciComponent;

extern const UciKind uci_reduced_kind, uci_bushing_kind, uci_table_kind;

int uci_component_init(UciComponent *c, const UciResource *res, char *msg);
void uci_component_free(UciComponent *c);
/* tunable k = value: 0 taken; otherwise refused with the reason in msg (nothing changes) */
int uci_set_tunable(UciComponent *c, int k, double value, char *msg);
int uci_set_load(UciComponent *c, int one_based, char *msg);
/* 1 = many rubber variants on the same lines follow (a bushing's; see uci_bushing.c); 0 = the direct solve */
int uci_set_variants(UciComponent *c, int on, char *msg);
/* one frequency line: D (n*n, row-major) and T (n); 0 ok, otherwise msg says why */
int uci_line(UciComponent *c, double f, cplx *D, cplx *T, char *msg);
/* loss_scale >= 0 and finite (the reduced and table kinds' only admissibility rule), or msg */
const char *uci_loss_scale_problem(double value, char *msg);

#endif
