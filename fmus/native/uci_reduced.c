/* A reduced model (Craig-Bampton, CB-UCI, a partner's matrices): the block form of thesis Eq 4.10,
 * A(w) = S + i S_eta - w^2 W, condensed to the interface (Eq 5.1):
 *   D = A_bb - A_bi A_ii^-1 A_ib,   T = -(g_b - A_bi A_ii^-1 g_i),
 * with A_ii diagonal for a uniform loss factor (components/evaluation.py reduced_line; fmus/runtime.py
 * Reduced). loss_scale multiplies the structural damping blocks S_eta. A full S_eta_ii may come with its
 * complex modes at loss_scale 1 (records cm_*: mu, S_eta_bi V, W_bi V, V^T g_i; evaluation.py modal_line):
 * at loss_scale 1 a line then costs O(n^2 m); at another loss_scale the inner block is solved directly,
 * O(m^3) per line (this code has no eigensolver). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uci_component.h"

typedef struct {
    int m, se_full; /* modes; Se_ii full (m x m) or diagonal (m) */
    const double *S_bb, *Se_bb0, *W_bb, *Se_bi0, *W_bi, *omega2, *Se_ii0, *loads, *loads_im; /* loads_im: NULL if real */
    double *Se_bb, *Se_bi, *Se_ii; /* the damping blocks times loss_scale */
    int i_scale;
    cplx *work;
    /* complex modes at loss_scale 1 (NULL: none): mu (m), S_eta_bi V, W_bi V (n x m), V^T g_i (loads x m) */
    const double *mu_re, *mu_im, *SeV_re, *SeV_im, *WV_re, *WV_im, *gm_re, *gm_im;
} Reduced;

static void applied(UciComponent *c) {
    Reduced *r = (Reduced *)c->state;
    int n = c->n, m = r->m, mm = r->se_full ? m * m : m;
    double value = c->tun_values[r->i_scale];
    for (int i = 0; i < n * n; i++) r->Se_bb[i] = value != 1.0 ? value * r->Se_bb0[i] : r->Se_bb0[i];
    for (int i = 0; i < n * m; i++) r->Se_bi[i] = value != 1.0 ? value * r->Se_bi0[i] : r->Se_bi0[i];
    for (int i = 0; i < mm; i++) r->Se_ii[i] = value != 1.0 ? value * r->Se_ii0[i] : r->Se_ii0[i];
}

static const char *problem(const UciComponent *c, const double *trial, char *msg) {
    return uci_loss_scale_problem(trial[((const Reduced *)c->state)->i_scale], msg);
}

static int init(UciComponent *c, const UciResource *res, char *msg) {
    Reduced *r = (Reduced *)calloc(1, sizeof(Reduced));
    if (!(c->state = r)) return snprintf(msg, UCI_MSG, "out of memory"), 1;
    int n = c->n;
    const UciRecord *ro = uci_find(res, "omega2"), *rs = uci_find(res, "Se_ii");
    if (!ro || !rs) return snprintf(msg, UCI_MSG, "component resource: omega2/Se_ii missing"), 1;
    if (uci_count_of(ro) > 100000) return snprintf(msg, UCI_MSG, "component resource: implausible mode count"), 1;
    int m = r->m = (int)uci_count_of(ro);
    r->se_full = rs->ndim == 2;
    if (!(r->S_bb = uci_f64(res, "S_bb", (uint64_t)n * n, msg)) || !(r->Se_bb0 = uci_f64(res, "Se_bb", (uint64_t)n * n, msg)) ||
        !(r->W_bb = uci_f64(res, "W_bb", (uint64_t)n * n, msg)) || !(r->Se_bi0 = uci_f64(res, "Se_bi", (uint64_t)n * m, msg)) ||
        !(r->W_bi = uci_f64(res, "W_bi", (uint64_t)n * m, msg)) || !(r->omega2 = uci_f64(res, "omega2", (uint64_t)m, msg)) ||
        !(r->Se_ii0 = uci_f64(res, "Se_ii", r->se_full ? (uint64_t)m * m : (uint64_t)m, msg)))
        return 1;
    if (c->n_loads && !(r->loads = uci_f64(res, "loads", (uint64_t)c->n_loads * (uint64_t)(n + m), msg))) return 1;
    if (c->n_loads && uci_find(res, "loads_im") && /* complex load vectors (an operational load with phase) */
        !(r->loads_im = uci_f64(res, "loads_im", (uint64_t)c->n_loads * (uint64_t)(n + m), msg))) return 1;
    if (uci_find(res, "cm_mu_re")) {
        uint64_t nm = (uint64_t)n * m, lm = (uint64_t)c->n_loads * m;
        if (!(r->mu_re = uci_f64(res, "cm_mu_re", m, msg)) || !(r->mu_im = uci_f64(res, "cm_mu_im", m, msg)) ||
            !(r->SeV_re = uci_f64(res, "cm_SeV_re", nm, msg)) || !(r->SeV_im = uci_f64(res, "cm_SeV_im", nm, msg)) ||
            !(r->WV_re = uci_f64(res, "cm_WV_re", nm, msg)) || !(r->WV_im = uci_f64(res, "cm_WV_im", nm, msg)))
            return 1;
        if (c->n_loads && (!(r->gm_re = uci_f64(res, "cm_loads_re", lm, msg)) || !(r->gm_im = uci_f64(res, "cm_loads_im", lm, msg))))
            return 1;
    }
    size_t work = 2 * (size_t)n * m + m + (r->se_full ? (size_t)m * m + (size_t)m * n : 0) + 16;
    r->Se_bb = (double *)malloc(sizeof(double) * ((size_t)n * n + 1));
    r->Se_bi = (double *)malloc(sizeof(double) * ((size_t)n * m + 1));
    r->Se_ii = (double *)malloc(sizeof(double) * ((r->se_full ? (size_t)m * m : (size_t)m) + 1));
    r->work = (cplx *)malloc(work * sizeof(cplx));
    if (!r->Se_bb || !r->Se_bi || !r->Se_ii || !r->work) return snprintf(msg, UCI_MSG, "out of memory"), 1;
    r->i_scale = uci_index_of(c->tun_names, c->n_tun, "loss_scale");
    if (r->i_scale < 0) return snprintf(msg, UCI_MSG, "component resource: no loss_scale"), 1;
    if (problem(c, c->tun_values, msg)) return 1;
    applied(c);
    return 0;
}

static void release(UciComponent *c) {
    Reduced *r = (Reduced *)c->state;
    free(r->Se_bb), free(r->Se_bi), free(r->Se_ii), free(r->work);
}

static int line(UciComponent *c, double f, cplx *D, cplx *T, char *msg) {
    const Reduced *r = (const Reduced *)c->state;
    int n = c->n, m = r->m;
    double w2 = pow(2 * UCI_PI * f, 2);
    cplx *A = r->work, *Y = A + (size_t)n * m; /* A_bi (n x m), Y = A_bi A_ii^-1 (n x m) */
    const double *g = c->load >= 0 ? r->loads + (size_t)c->load * (n + m) : NULL;
    const double *gi = c->load >= 0 && r->loads_im ? r->loads_im + (size_t)c->load * (n + m) : NULL;
    const double *gm_re = NULL, *gm_im = NULL; /* the modal load V^T g_i on the complex-modes path */
    int modal = m && r->mu_re && c->tun_values[r->i_scale] == 1.0;
    if (modal) { /* complex modes: A = A_bi V, Y = A / (mu - w2) */
        for (int i = 0; i < n * m; i++) A[i] = C(-r->SeV_im[i] - w2 * r->WV_re[i], r->SeV_re[i] - w2 * r->WV_im[i]);
        for (int i = 0; i < n; i++)
            for (int k = 0; k < m; k++) Y[i * m + k] = cdiv(A[i * m + k], C(r->mu_re[k] - w2, r->mu_im[k]));
        if (g) gm_re = r->gm_re + (size_t)c->load * m, gm_im = r->gm_im + (size_t)c->load * m;
    } else {
        for (int i = 0; i < n * m; i++) A[i] = C(-w2 * r->W_bi[i], r->Se_bi[i]);
    }
    if (modal) {
        /* Y is complete */
    } else if (m && !r->se_full) { /* A_ii diagonal: one reciprocal per mode */
        cplx *inv = Y + (size_t)n * m;
        for (int k = 0; k < m; k++) inv[k] = rdivc(1.0, C(r->omega2[k] - w2, r->Se_ii[k]));
        for (int i = 0; i < n; i++)
            for (int k = 0; k < m; k++) Y[i * m + k] = cmul(A[i * m + k], inv[k]);
    } else if (m) {
        cplx *Aii = Y + (size_t)n * m, *X = Aii + (size_t)m * m; /* A_ii X = A_bi^T */
        for (int i = 0; i < m; i++)
            for (int j = 0; j < m; j++) Aii[i * m + j] = C(i == j ? r->omega2[i] - w2 : 0.0, r->Se_ii[i * m + j]);
        for (int k = 0; k < m; k++)
            for (int i = 0; i < n; i++) X[k * n + i] = A[i * m + k];
        if (uci_lu_solve(Aii, m, X, n)) return snprintf(msg, UCI_MSG, "singular inner block at %g Hz", f), 1;
        for (int i = 0; i < n; i++)
            for (int k = 0; k < m; k++) Y[i * m + k] = X[k * n + i];
    }
    for (int i = 0; i < n; i++) {
        for (int j = i; j < n; j++) { /* D = D^T: the upper triangle, mirrored */
            double re = 0.0, im = 0.0;
            const cplx *y = Y + (size_t)i * m, *a = A + (size_t)j * m;
            for (int k = 0; k < m; k++) {
                re += y[k].re * a[k].re - y[k].im * a[k].im;
                im += y[k].re * a[k].im + y[k].im * a[k].re;
            }
            D[i * n + j] = C(r->S_bb[i * n + j] - w2 * r->W_bb[i * n + j] - re, r->Se_bb[i * n + j] - im);
            D[j * n + i] = D[i * n + j];
        }
        cplx acc = C(0.0, 0.0); /* T = -(g_b - Y g_i), g complex where loads_im is given */
        if (modal && gm_re) /* on the complex-modes path Y multiplies the modal load V^T g_i */
            for (int k = 0; k < m; k++) acc = cadd(acc, cmul(Y[i * m + k], C(gm_re[k], gm_im[k])));
        else if (g && m && !modal)
            for (int k = 0; k < m; k++) acc = cadd(acc, cmul(Y[i * m + k], C(g[n + k], gi ? gi[n + k] : 0.0)));
        T[i] = C(-((g ? g[i] : 0.0) - acc.re), -((gi ? gi[i] : 0.0) - acc.im));
    }
    return 0;
}

const UciKind uci_reduced_kind = {"reduced", init, release, problem, applied, line, NULL};
