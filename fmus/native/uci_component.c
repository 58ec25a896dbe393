/* What every kind of component shares (uci_component.h): names, tunables, declared range, load cases. */
#include "uci_component.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const UciKind *const KINDS[] = {&uci_reduced_kind, &uci_bushing_kind, &uci_table_kind};

int uci_component_init(UciComponent *c, const UciResource *res, char *msg) {
    memset(c, 0, sizeof(*c));
    c->load = -1;
    char *kind = uci_text(res, "kind", msg);
    if (!kind) return 1;
    for (size_t k = 0; k < sizeof KINDS / sizeof KINDS[0]; k++)
        if (strcmp(kind, KINDS[k]->name) == 0) c->kind = KINDS[k];
    free(kind);
    if (!c->kind) return snprintf(msg, UCI_MSG, "component resource: unknown kind"), 1;
    const UciRecord *rn = uci_find(res, "n_dofs");
    if (!rn || rn->type != 2 || rn->nbytes < 8) return snprintf(msg, UCI_MSG, "component resource: n_dofs missing"), 1;
    int64_t n64;
    memcpy(&n64, rn->data, sizeof n64);
    if (n64 < 6 || n64 > 6000) return snprintf(msg, UCI_MSG, "component resource: n_dofs = %lld", (long long)n64), 1;
    int n = c->n = (int)n64;
    char *s;
    if (!(s = uci_text(res, "iface_names", msg))) return 1;
    if (!(c->iface_names = uci_split(s, &c->n_if))) return free(s), snprintf(msg, UCI_MSG, "out of memory"), 1;
    if (6 * c->n_if != n) return snprintf(msg, UCI_MSG, "component resource: %d interfaces for %d DOFs", c->n_if, n), 1;
    if (!(c->iface_ref = uci_f64(res, "iface_ref", 3 * (uint64_t)c->n_if, msg))) return 1;
    if (!(c->iface_axes = uci_f64(res, "iface_axes", 9 * (uint64_t)c->n_if, msg))) return 1;
    if (!(s = uci_text(res, "load_names", msg))) return 1;
    if (!(c->load_names = uci_split(s, &c->n_loads))) return free(s), snprintf(msg, UCI_MSG, "out of memory"), 1;
    if (c->n_loads) c->load = 0;
    if (!(s = uci_text(res, "tunable_names", msg))) return 1;
    if (!(c->tun_names = uci_split(s, &c->n_tun))) return free(s), snprintf(msg, UCI_MSG, "out of memory"), 1;
    const double *tv = uci_f64(res, "tunable_values", (uint64_t)c->n_tun, msg);
    if (c->n_tun && !tv) return 1;
    c->tun_values = (double *)malloc((c->n_tun ? (size_t)c->n_tun : 1) * sizeof(double));
    if (!c->tun_values) return snprintf(msg, UCI_MSG, "out of memory"), 1;
    if (c->n_tun) memcpy(c->tun_values, tv, (size_t)c->n_tun * sizeof(double));
    const double *fr = uci_f64(res, "f_range", 2, msg);
    if (!fr) return 1;
    c->f_lo = fr[0], c->f_hi = fr[1];
    return c->kind->init(c, res, msg);
}

void uci_component_free(UciComponent *c) {
    if (c->kind && c->state) c->kind->free(c);
    free(c->state);
    if (c->tun_names) free(c->tun_names[0]), free(c->tun_names);
    if (c->load_names) free(c->load_names[0]), free(c->load_names);
    if (c->iface_names) free(c->iface_names[0]), free(c->iface_names);
    free(c->tun_values);
    memset(c, 0, sizeof(*c));
}

const char *uci_loss_scale_problem(double value, char *msg) {
    if (isfinite(value) && value >= 0) return NULL;
    return snprintf(msg, UCI_MSG, "loss_scale=%g must be >= 0 (a negative one is active)", value), msg;
}

int uci_set_tunable(UciComponent *c, int k, double value, char *msg) {
    if (k < 0 || k >= c->n_tun) return snprintf(msg, UCI_MSG, "not a tunable parameter"), 1;
    double old = c->tun_values[k];
    c->tun_values[k] = value; /* the trial values: every tunable as it would be */
    if (c->kind->problem(c, c->tun_values, msg)) {
        c->tun_values[k] = old;
        return 1;
    }
    if (c->kind->applied) c->kind->applied(c);
    return 0;
}

int uci_set_load(UciComponent *c, int one_based, char *msg) {
    if (one_based < 1 || one_based > c->n_loads)
        return snprintf(msg, UCI_MSG, "load_case = %d refused: the component has %d load case(s)", one_based, c->n_loads), 1;
    c->load = one_based - 1;
    return 0;
}

int uci_set_variants(UciComponent *c, int on, char *msg) {
    if (!c->kind->set_variants) return snprintf(msg, UCI_MSG, "rubber_variants: not a bushing"), 1;
    return c->kind->set_variants(c, on, msg);
}

int uci_line(UciComponent *c, double f, cplx *D, cplx *T, char *msg) {
    if (!(isfinite(f) && f >= 0)) return snprintf(msg, UCI_MSG, "frequency %g Hz must be >= 0", f), 1;
    return c->kind->line(c, f, D, T, msg);
}
