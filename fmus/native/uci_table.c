/* D(f) and T(f) tables (a partner's or a measurement's), interpolated linearly between lines and refused
 * outside the table (components/evaluation.py table_lines; fmus/runtime.py Table). */
#include <stdio.h>
#include <stdlib.h>

#include "uci_component.h"

typedef struct {
    int nf;
    const double *f_table, *D_re, *D_im, *T_re, *T_im; /* T_re, T_im: NULL without load cases */
} Table;

static const char *problem(const UciComponent *c, const double *trial, char *msg) {
    (void)c, (void)trial, (void)msg;
    return NULL; /* a table has no tunable parameters */
}

static int init(UciComponent *c, const UciResource *res, char *msg) {
    Table *t = (Table *)calloc(1, sizeof(Table));
    if (!(c->state = t)) return snprintf(msg, UCI_MSG, "out of memory"), 1;
    int n = c->n;
    const UciRecord *rf = uci_find(res, "f_table");
    if (!rf || rf->type != 1 || uci_count_of(rf) < 2 || uci_count_of(rf) > 10000000)
        return snprintf(msg, UCI_MSG, "component resource: f_table missing"), 1;
    t->nf = (int)uci_count_of(rf);
    if (!(t->f_table = uci_f64(res, "f_table", (uint64_t)t->nf, msg)) ||
        !(t->D_re = uci_f64(res, "D_re", (uint64_t)t->nf * n * n, msg)) ||
        !(t->D_im = uci_f64(res, "D_im", (uint64_t)t->nf * n * n, msg)))
        return 1;
    if (uci_find(res, "T_re") && (!(t->T_re = uci_f64(res, "T_re", (uint64_t)t->nf * n, msg)) ||
                                  !(t->T_im = uci_f64(res, "T_im", (uint64_t)t->nf * n, msg))))
        return 1;
    return 0;
}

static void release(UciComponent *c) { (void)c; /* the table lives in the resource */ }

static int line(UciComponent *c, double f, cplx *D, cplx *T, char *msg) {
    const Table *t = (const Table *)c->state;
    int n = c->n, nf = t->nf;
    const double *ft = t->f_table;
    if (f < ft[0] * (1 - 1e-12) || f > ft[nf - 1] * (1 + 1e-12))
        return snprintf(msg, UCI_MSG, "%g Hz is outside the table %g-%g Hz", f, ft[0], ft[nf - 1]), 1;
    double x = f < ft[0] ? ft[0] : (f > ft[nf - 1] ? ft[nf - 1] : f);
    int k = 0;
    while (k < nf - 1 && ft[k + 1] <= x) k++; /* searchsorted(right) - 1 */
    if (k > nf - 2) k = nf - 2;
    double w = (x - ft[k]) / (ft[k + 1] - ft[k]);
    for (int i = 0; i < n * n; i++) {
        size_t a = (size_t)k * n * n + i, b = a + (size_t)n * n;
        D[i] = C((1 - w) * t->D_re[a] + w * t->D_re[b], (1 - w) * t->D_im[a] + w * t->D_im[b]);
    }
    for (int i = 0; i < n; i++) {
        size_t a = (size_t)k * n + i, b = a + n;
        T[i] = (c->load >= 0 && t->T_re) ? C((1 - w) * t->T_re[a] + w * t->T_re[b], (1 - w) * t->T_im[a] + w * t->T_im[b])
                                         : C(0.0, 0.0);
    }
    return 0;
}

const UciKind uci_table_kind = {"table", init, release, problem, NULL, line, NULL};
