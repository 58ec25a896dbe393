/* The reduced rubber bushing (components/parts/bushing_reduced.py; fmus/runtime.py Bushing; docs/bushing.md):
 * per harmonic n = 0, 1
 *   D_h = G [A_qq - A_qu A_uu^-1 A_uq],  A = A_dev - mu2 M + V / mu1,  mu1 = G/K,  mu2 = w^2 rho / G,
 * assembled to the 12 x 12 D of the inner (DOFs 0-5) and outer (6-11) sleeves, for the rubber of the moment
 * (constant loss, fractional Zener or a DMA table; its tunables rubber.* and loss_scale) and refused
 * outside the validated (mu1, mu2) domain.
 *
 * Rubber variants (set_variants): with K and rho fixed, each line's harmonics are diagonalised once and a
 * further shear modulus costs a sum instead of an r x r solve (components/evaluation.py bushing_spectrum),
 * under the rule every runtime follows (UCI_SPECTRAL_TOLERANCE, generated from components/evaluation.py):
 * a line's spectrum is checked against its direct solve at the first G and again at any |G|/K below
 * UCI_SPECTRAL_RECHECK times the smallest checked, and a line that fails keeps the direct solve. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uci_component.h"
#include "uci_variables.h"

enum { UCI_CONSTANT_LOSS = 0, UCI_FRACTIONAL_ZENER = 1, UCI_TABULATED = 2 };
#define UCI_CACHE_LINES 4096 /* spectra kept (~5.5 kB each for the shipped bushings); then the cache starts again */

typedef struct {
    int rubber, n_table, r[2], i_scale, i_rubber[6];
    const double *table, *h[2][9];
    double domain[6];
    /* rubber variants: per-line spectra for the current bulk modulus and density */
    int n_cached, last;
    double cache_bulk, cache_rho;
    double *Li[2], *Vt[2], *Mt[2]; /* per harmonic, r x r, made on first use */
    double *cache_f, *cache_data;  /* UCI_CACHE_LINES lines: frequency; per harmonic B_qq, P, Q, lambda */
    int *cache_ok;                 /* 1: the line's spectrum is used, 0: its direct solve (the check failed) */
    double *cache_mu;              /* the smallest |mu1| = |G|/K at which the line's spectrum was checked */
    cplx *work;
} Bushing;

#define B(c) ((Bushing *)(c)->state)

static void variants_free(UciComponent *c);

static const char *BUSHING_MATRICES[9] = {"qq_dev", "qq_mass", "qq_vol", "qu_dev", "qu_mass", "qu_vol",
                                          "uu_dev", "uu_mass", "uu_vol"};
/* harmonic coordinates -> 12 x 12 bushing DOFs (inner 0-5, outer 6-11) */
static const int MAP_IDX[3][4] = {{2, 5, 8, 11}, {0, 4, 6, 10}, {1, 3, 7, 9}};
static const double MAP_SIGN[3][4] = {{1, 1, 1, 1}, {1, 1, 1, 1}, {1, -1, 1, -1}};
static const char *RUBBER_NAMES[3][6] = {{"G", "eta", "bulk", "rho", NULL, NULL},
                                         {"G0", "Ginf", "tau", "alpha", "bulk", "rho"},
                                         {"bulk", "rho", NULL, NULL, NULL, NULL}};
static const int RUBBER_COUNT[3] = {4, 6, 2};

static double rubber_value(const UciComponent *c, int k) { return c->tun_values[B(c)->i_rubber[k]]; }

static cplx shear_modulus(const UciComponent *c, const double *v, double f) {
    if (B(c)->rubber == UCI_CONSTANT_LOSS) return C(v[0], v[0] * v[1]);
    if (B(c)->rubber == UCI_FRACTIONAL_ZENER) { /* (i w tau)^alpha = (w tau)^alpha e^{i alpha pi/2} */
        double x = 2.0 * UCI_PI * f * v[2], a = x > 0 ? pow(x, v[3]) : 0.0;
        cplx s = C(a * cos(v[3] * UCI_PI / 2), a * sin(v[3] * UCI_PI / 2));
        return cdiv(C(v[0] + v[1] * s.re, v[1] * s.im), C(1.0 + s.re, s.im));
    }
    /* tabulated: G', G'' linear in log f between table lines (clamped at the ends) */
    const double *ft = B(c)->table, *g1 = B(c)->table + B(c)->n_table, *g2 = B(c)->table + 2 * B(c)->n_table;
    int n = B(c)->n_table;
    double x = log(f < ft[0] ? ft[0] : (f > ft[n - 1] ? ft[n - 1] : f));
    double a, b;
    if (x <= log(ft[0])) {
        a = g1[0], b = g2[0];
    } else if (x >= log(ft[n - 1])) {
        a = g1[n - 1], b = g2[n - 1];
    } else {
        int j = 0;
        while (j < n - 2 && log(ft[j + 1]) <= x) j++;
        double x0 = log(ft[j]), x1 = log(ft[j + 1]);
        a = (g1[j + 1] - g1[j]) / (x1 - x0) * (x - x0) + g1[j];
        b = (g2[j + 1] - g2[j]) / (x1 - x0) * (x - x0) + g2[j];
    }
    return C(a, b);
}

static const char *rubber_problem(int model, const double *v, char *msg) {
    for (int k = 0; k < RUBBER_COUNT[model]; k++)
        if (!isfinite(v[k])) return snprintf(msg, UCI_MSG, "%s must be a finite number", RUBBER_NAMES[model][k]), msg;
    double bulk = v[RUBBER_COUNT[model] - 2], rho = v[RUBBER_COUNT[model] - 1];
    if (model == UCI_CONSTANT_LOSS) {
        if (!(v[0] > 0)) return snprintf(msg, UCI_MSG, "shear modulus G=%g must be > 0", v[0]), msg;
        if (!(v[1] >= 0)) return snprintf(msg, UCI_MSG, "loss factor eta=%g must be >= 0 (a negative one is active)", v[1]), msg;
    } else if (model == UCI_FRACTIONAL_ZENER) {
        if (!(v[0] > 0)) return snprintf(msg, UCI_MSG, "static shear modulus G0=%g must be > 0", v[0]), msg;
        if (!(v[1] >= v[0]))
            return snprintf(msg, UCI_MSG, "Ginf=%g < G0=%g; the fractional Zener model is passive only for Ginf >= G0",
                            v[1], v[0]), msg;
        if (!(v[2] > 0)) return snprintf(msg, UCI_MSG, "relaxation time tau=%g must be > 0", v[2]), msg;
        if (!(v[3] > 0.0 && v[3] < 1.0)) return snprintf(msg, UCI_MSG, "fractional order alpha=%g must be in (0, 1)", v[3]), msg;
    }
    if (!(bulk > 0)) return snprintf(msg, UCI_MSG, "bulk modulus K=%g must be > 0", bulk), msg;
    if (!(rho > 0)) return snprintf(msg, UCI_MSG, "density rho=%g must be > 0", rho), msg;
    return NULL;
}

static const char *outside_domain(cplx mu1, cplx mu2, const double *d, char *msg) {
    double a1 = cabs_(mu1), p1 = atan2(mu1.im, mu1.re), a2 = cabs_(mu2);
    if (!(d[0] * (1 - 1e-12) <= a1 && a1 <= d[1] * (1 + 1e-12)))
        return snprintf(msg, UCI_MSG, "|G*|/K = %.4g outside %.4g ... %.4g", a1, d[0], d[1]), msg;
    if (p1 > d[3] + 1e-12 || p1 < -1e-12 || (p1 < d[2] - 1e-12 && a2 > d[5] * (1 + 1e-12)))
        return snprintf(msg, UCI_MSG, "loss angle %.4g deg outside %.4g ... %.4g deg (down to 0 only where "
                        "w^2 rho/|G*| <= %.4g 1/m^2)", p1 * 180 / UCI_PI, d[2] * 180 / UCI_PI, d[3] * 180 / UCI_PI, d[5]), msg;
    if (a2 > d[4] * (1 + 1e-12))
        return snprintf(msg, UCI_MSG, "w^2 rho/|G*| = %.4g 1/m^2 above %.4g (frequency or density too high, or "
                        "modulus too low)", a2, d[4]), msg;
    return NULL;
}

static const char *rubber_problem_of(const UciComponent *c, const double *v, double scale, char *msg) {
    /* admissibility only: the validated domain is checked per line, where the rubber is used */
    const char *why = rubber_problem(B(c)->rubber, v, msg);
    if (why) return why;
    if (!(isfinite(scale) && scale >= 0))
        return snprintf(msg, UCI_MSG, "loss_scale=%g must be >= 0 (a negative one is active)", scale), msg;
    return NULL;
}

static void bushing_harmonic(const UciComponent *c, int h, cplx mu1, cplx mu2, cplx G, cplx *work, cplx *Dh) {
    int r = B(c)->r[h];
    const double *const *M = B(c)->h[h];
    cplx *Auu = work, *X = work + (size_t)r * r, *Aqu = X + 4 * (size_t)r, Aqq[16];
    cplx inv1 = rdivc(1.0, mu1);
    /* A = A_dev - mu2 M + V / mu1 */
    for (int i = 0; i < 16; i++) Aqq[i] = cadd(csub(C(M[0][i], 0.0), cscale(mu2, M[1][i])), cscale(inv1, M[2][i]));
    for (int i = 0; i < 4 * r; i++) Aqu[i] = cadd(csub(C(M[3][i], 0.0), cscale(mu2, M[4][i])), cscale(inv1, M[5][i]));
    for (int i = 0; i < r * r; i++) Auu[i] = cadd(csub(C(M[6][i], 0.0), cscale(mu2, M[7][i])), cscale(inv1, M[8][i]));
    for (int k = 0; k < r; k++)
        for (int j = 0; j < 4; j++) X[k * 4 + j] = Aqu[j * r + k];
    uci_lu_solve(Auu, r, X, 4);
    cplx D[16];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            cplx acc = C(0.0, 0.0);
            for (int k = 0; k < r; k++) acc = cadd(acc, cmul(Aqu[i * r + k], X[k * 4 + j]));
            D[i * 4 + j] = cmul(G, csub(Aqq[i * 4 + j], acc));
        }
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) Dh[i * 4 + j] = cscale(cadd(D[i * 4 + j], D[j * 4 + i]), 0.5);
}

static size_t spectrum_size(const UciComponent *c) { return 32 + 9 * (size_t)(B(c)->r[0] + B(c)->r[1]); }

static void variants_free(UciComponent *c) {
    for (int h = 0; h < 2; h++) free(B(c)->Li[h]), free(B(c)->Vt[h]), free(B(c)->Mt[h]), B(c)->Li[h] = B(c)->Vt[h] = B(c)->Mt[h] = NULL;
    free(B(c)->cache_f), free(B(c)->cache_data), free(B(c)->cache_ok), free(B(c)->cache_mu);
    B(c)->cache_f = B(c)->cache_data = B(c)->cache_mu = NULL, B(c)->cache_ok = NULL;
    B(c)->n_cached = B(c)->last = 0;
}

/* A_uu = L L^T (dev, positive definite), Li = L^-1, Vt = Li V Li^T, Mt = Li M Li^T: the standard form of the
   pencil of every line */
static int variants_prepare(UciComponent *c, char *msg) {
    for (int h = 0; h < 2; h++) {
        int r = B(c)->r[h];
        const double *A = B(c)->h[h][6];
        double *L = (double *)calloc((size_t)r * r, sizeof(double)), *Li = (double *)calloc((size_t)r * r, sizeof(double));
        double *X = (double *)malloc((size_t)r * r * sizeof(double));
        B(c)->Li[h] = Li, B(c)->Vt[h] = (double *)malloc((size_t)r * r * sizeof(double)), B(c)->Mt[h] = (double *)malloc((size_t)r * r * sizeof(double));
        if (!L || !Li || !X || !B(c)->Vt[h] || !B(c)->Mt[h]) return free(L), free(X), snprintf(msg, UCI_MSG, "out of memory"), 1;
        for (int j = 0; j < r; j++) { /* Cholesky */
            double d = A[j * r + j];
            for (int k = 0; k < j; k++) d -= L[j * r + k] * L[j * r + k];
            if (!(d > 0)) return free(L), free(X), snprintf(msg, UCI_MSG, "harmonic %d: A_uu is not positive definite", h), 1;
            L[j * r + j] = sqrt(d);
            for (int i = j + 1; i < r; i++) {
                double v = A[i * r + j];
                for (int k = 0; k < j; k++) v -= L[i * r + k] * L[j * r + k];
                L[i * r + j] = v / L[j * r + j];
            }
        }
        for (int j = 0; j < r; j++) /* Li = L^-1, column by column (lower triangular) */
            for (int i = j; i < r; i++) {
                double v = i == j ? 1.0 : 0.0;
                for (int k = j; k < i; k++) v -= L[i * r + k] * Li[k * r + j];
                Li[i * r + j] = v / L[i * r + i];
            }
        for (int m = 0; m < 2; m++) { /* Vt (from uu_vol, record 8), Mt (uu_mass, record 7) */
            const double *B = B(c)->h[h][m == 0 ? 8 : 7];
            double *out = m == 0 ? B(c)->Vt[h] : B(c)->Mt[h];
            for (int i = 0; i < r; i++) /* X = Li B */
                for (int j = 0; j < r; j++) {
                    double v = 0.0;
                    for (int k = 0; k <= i; k++) v += Li[i * r + k] * B[k * r + j];
                    X[i * r + j] = v;
                }
            for (int i = 0; i < r; i++) /* out = X Li^T */
                for (int j = 0; j < r; j++) {
                    double v = 0.0;
                    for (int k = 0; k <= j; k++) v += X[i * r + k] * Li[j * r + k];
                    out[i * r + j] = v;
                }
        }
        free(L), free(X);
    }
    B(c)->cache_f = (double *)malloc(UCI_CACHE_LINES * sizeof(double));
    B(c)->cache_ok = (int *)malloc(UCI_CACHE_LINES * sizeof(int));
    B(c)->cache_mu = (double *)malloc(UCI_CACHE_LINES * sizeof(double));
    B(c)->cache_data = (double *)malloc(UCI_CACHE_LINES * spectrum_size(c) * sizeof(double));
    if (!B(c)->cache_f || !B(c)->cache_ok || !B(c)->cache_mu || !B(c)->cache_data) return snprintf(msg, UCI_MSG, "out of memory"), 1;
    B(c)->n_cached = B(c)->last = 0;
    return 0;
}

static int set_variants(UciComponent *c, int on, char *msg) {
    if (!on) {
        variants_free(c);
        c->variants = 0;
        return 0;
    }
    if (!c->variants) {
        if (variants_prepare(c, msg)) return variants_free(c), 1;
        c->variants = 1;
    }
    /* the spectra are for the bulk modulus and density of this moment (the rubber's last two values) */
    double bulk = rubber_value(c, RUBBER_COUNT[B(c)->rubber] - 2), rho = rubber_value(c, RUBBER_COUNT[B(c)->rubber] - 1);
    if (bulk != B(c)->cache_bulk || rho != B(c)->cache_rho) B(c)->n_cached = B(c)->last = 0, B(c)->cache_bulk = bulk, B(c)->cache_rho = rho;
    return 0;
}

/* one line's spectrum for c2 = w^2 rho / K into out: per harmonic B_qq (16), P (4 r), Q (4 r), lambda (r);
   1 if the eigensolver failed */
static int line_spectrum(UciComponent *c, double c2, double *out) {
    for (int h = 0; h < 2; h++) {
        int r = B(c)->r[h];
        const double *const *M = B(c)->h[h];
        double *Bqq = out, *P = out + 16, *Q = P + 4 * r, *lam = Q + 4 * r;
        double *Y = (double *)B(c)->work, *Phi = Y + (size_t)r * r, *e = Phi + (size_t)r * r; /* 2 r^2 + r doubles */
        for (int i = 0; i < r * r; i++) Y[i] = B(c)->Vt[h][i] - c2 * B(c)->Mt[h][i];
        if (uci_symmetric_eigen(Y, r, lam, e)) return 1;
        const double *Li = B(c)->Li[h];
        for (int i = 0; i < r; i++) /* Phi = Li^T Y */
            for (int k = 0; k < r; k++) {
                double v = 0.0;
                for (int j = i; j < r; j++) v += Li[j * r + i] * Y[j * r + k];
                Phi[i * r + k] = v;
            }
        for (int i = 0; i < 16; i++) Bqq[i] = M[2][i] - c2 * M[1][i];
        for (int i = 0; i < 4; i++)
            for (int k = 0; k < r; k++) {
                double p = 0.0, q = 0.0;
                for (int j = 0; j < r; j++) {
                    p += M[3][i * r + j] * Phi[j * r + k];
                    q += (M[5][i * r + j] - c2 * M[4][i * r + j]) * Phi[j * r + k];
                }
                P[i * r + k] = p, Q[i * r + k] = q;
            }
        out = lam + r;
    }
    return 0;
}

/* D_h = G A_qq + K B_qq - K X (mu1 I + Lambda)^-1 X^T, X = mu1 P + Q (evaluation.bushing_spectral_harmonic) */
static void spectral_harmonic(const UciComponent *c, int h, const double *spec, cplx G, double bulk, cplx *Dh) {
    int r = B(c)->r[h];
    const double *Aqq = B(c)->h[h][0], *Bqq = spec, *P = spec + 16, *Q = P + 4 * r, *lam = Q + 4 * r;
    cplx mu1 = cscale(G, 1.0 / bulk), *X = B(c)->work, *wk = X + 4 * (size_t)r;
    for (int k = 0; k < r; k++) wk[k] = rdivc(1.0, C(mu1.re + lam[k], mu1.im));
    for (int i = 0; i < 4 * r; i++) X[i] = C(mu1.re * P[i] + Q[i], mu1.im * P[i]);
    for (int i = 0; i < 4; i++)
        for (int j = i; j < 4; j++) {
            cplx acc = C(0.0, 0.0);
            for (int k = 0; k < r; k++) acc = cadd(acc, cmul(cmul(X[i * r + k], wk[k]), X[j * r + k]));
            cplx d = cadd(cscale(G, Aqq[i * 4 + j]), cscale(csub(C(Bqq[i * 4 + j], 0.0), acc), bulk));
            cplx e = cadd(cscale(G, Aqq[j * 4 + i]), cscale(csub(C(Bqq[j * 4 + i], 0.0), acc), bulk));
            Dh[i * 4 + j] = Dh[j * 4 + i] = cscale(cadd(d, e), 0.5);
        }
}

/* the spectra's terms of order K cancel to order G, so their rounding grows as K/|G|: the line's spectrum against
   its direct solve at this G, kept if within 1e-9 of the largest entry */
static int spectrum_checks(UciComponent *c, const double *spec, double bulk, cplx mu1, cplx mu2, cplx G) {
    cplx a[16], b[16];
    double err = 0.0, ref = 0.0;
    for (int h = 0; h < 2; h++) {
        bushing_harmonic(c, h, mu1, mu2, G, B(c)->work, a);
        spectral_harmonic(c, h, spec, G, bulk, b);
        for (int i = 0; i < 16; i++) {
            err = fmax(err, cabs_(csub(a[i], b[i])));
            ref = fmax(ref, cabs_(a[i]));
        }
        spec += 16 + 9 * B(c)->r[h];
    }
    return err <= UCI_SPECTRAL_TOLERANCE * ref;
}

/* line f's spectrum (made on first use, for the K and rho of uci_set_variants), checked against the direct
   solve at the first G and again at any G four times softer than those checked; NULL: the direct solve */
static const double *cached_spectrum(UciComponent *c, double f, double bulk, double rho, cplx mu1, cplx mu2, cplx G) {
    if (bulk != B(c)->cache_bulk || rho != B(c)->cache_rho) return NULL; /* other K or rho: as in process, direct */
    if (B(c)->n_cached == UCI_CACHE_LINES) B(c)->n_cached = B(c)->last = 0;  /* a longer grid: start again */
    size_t size = spectrum_size(c);
    int hit = -1;
    if (B(c)->last + 1 < B(c)->n_cached && B(c)->cache_f[B(c)->last + 1] == f) hit = B(c)->last + 1; /* a sweep, line after line */
    for (int k = 0; hit < 0 && k < B(c)->n_cached; k++)
        if (B(c)->cache_f[k] == f) hit = k;
    double a1 = cabs_(mu1);
    if (hit < 0) {
        hit = B(c)->n_cached++;
        double *spec = B(c)->cache_data + (size_t)hit * size;
        B(c)->cache_f[hit] = f;
        B(c)->cache_ok[hit] = !line_spectrum(c, pow(2 * UCI_PI * f, 2) * rho / bulk, spec) &&
                           spectrum_checks(c, spec, bulk, mu1, mu2, G);
        B(c)->cache_mu[hit] = a1;
    } else if (B(c)->cache_ok[hit] && a1 < UCI_SPECTRAL_RECHECK * B(c)->cache_mu[hit]) {
        B(c)->cache_ok[hit] = spectrum_checks(c, B(c)->cache_data + (size_t)hit * size, bulk, mu1, mu2, G);
        B(c)->cache_mu[hit] = a1;
    }
    B(c)->last = hit;
    return B(c)->cache_ok[hit] ? B(c)->cache_data + (size_t)hit * size : NULL;
}

static int line(UciComponent *c, double f, cplx *D, cplx *T, char *msg) {
    double v[6];
    for (int j = 0; j < RUBBER_COUNT[B(c)->rubber]; j++) v[j] = rubber_value(c, j);
    if (B(c)->rubber == UCI_TABULATED &&
        !(B(c)->table[0] * (1 - 1e-12) <= f && f <= B(c)->table[B(c)->n_table - 1] * (1 + 1e-12)))
        return snprintf(msg, UCI_MSG, "%g Hz is outside the rubber's DMA table", f), 1;
    double bulk = v[RUBBER_COUNT[B(c)->rubber] - 2], rho = v[RUBBER_COUNT[B(c)->rubber] - 1];
    cplx G = shear_modulus(c, v, f);
    G.im *= c->tun_values[B(c)->i_scale];
    cplx mu1 = cscale(G, 1.0 / bulk), mu2 = rdivc(pow(2 * UCI_PI * f, 2) * rho, G);
    char why[UCI_MSG];
    if (outside_domain(mu1, mu2, B(c)->domain, why))
        return snprintf(msg, UCI_MSG, "at %g Hz the rubber is outside the reduced bushing's validated range (%.300s)", f, why), 1;
    cplx D0[16], D1[16];
    const double *spec = c->variants ? cached_spectrum(c, f, bulk, rho, mu1, mu2, G) : NULL;
    if (spec) {
        spectral_harmonic(c, 0, spec, G, bulk, D0);
        spectral_harmonic(c, 1, spec + 16 + 9 * B(c)->r[0], G, bulk, D1);
    } else {
        bushing_harmonic(c, 0, mu1, mu2, G, B(c)->work, D0);
        bushing_harmonic(c, 1, mu1, mu2, G, B(c)->work, D1);
    }
    for (int i = 0; i < 144; i++) D[i] = C(0.0, 0.0);
    for (int b = 0; b < 3; b++) {
        const cplx *Dh = b == 0 ? D0 : D1;
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++)
                D[MAP_IDX[b][i] * 12 + MAP_IDX[b][j]] =
                    cadd(D[MAP_IDX[b][i] * 12 + MAP_IDX[b][j]], cscale(Dh[i * 4 + j], MAP_SIGN[b][i] * MAP_SIGN[b][j]));
    }
    for (int i = 0; i < 12; i++) T[i] = C(0.0, 0.0);
    return 0;
}

static const char *problem(const UciComponent *c, const double *trial, char *msg) {
    /* admissibility only: the validated domain is checked per line, where the rubber is used */
    double v[6];
    for (int j = 0; j < RUBBER_COUNT[B(c)->rubber]; j++) v[j] = trial[B(c)->i_rubber[j]];
    return rubber_problem_of(c, v, trial[B(c)->i_scale], msg);
}

static int init(UciComponent *c, const UciResource *res, char *msg) {
    Bushing *b = (Bushing *)calloc(1, sizeof(Bushing));
    if (!(c->state = b)) return snprintf(msg, UCI_MSG, "out of memory"), 1;
    char *model = uci_text(res, "rubber_model", msg);
    if (!model) return 1;
    b->rubber = strcmp(model, "constant_loss") == 0 ? UCI_CONSTANT_LOSS
                : strcmp(model, "fractional_zener") == 0 ? UCI_FRACTIONAL_ZENER
                : strcmp(model, "tabulated") == 0 ? UCI_TABULATED : -1;
    free(model);
    if (b->rubber < 0) return snprintf(msg, UCI_MSG, "component resource: unknown rubber model"), 1;
    if (b->rubber == UCI_TABULATED) {
        const UciRecord *rt = uci_find(res, "rubber_table");
        if (!rt || rt->ndim != 2 || rt->shape[0] != 3) return snprintf(msg, UCI_MSG, "rubber_table missing"), 1;
        if (rt->type != 1 || rt->shape[1] < 1 || rt->nbytes != 8 * 3 * rt->shape[1])
            return snprintf(msg, UCI_MSG, "rubber_table of the wrong type or size"), 1;
        b->table = (const double *)rt->data;
        b->n_table = (int)rt->shape[1];
    }
    b->i_scale = uci_index_of(c->tun_names, c->n_tun, "loss_scale");
    for (int k = 0; k < RUBBER_COUNT[b->rubber]; k++) {
        char name[64];
        snprintf(name, sizeof name, "rubber.%s", RUBBER_NAMES[b->rubber][k]);
        b->i_rubber[k] = uci_index_of(c->tun_names, c->n_tun, name);
        if (b->i_rubber[k] < 0) return snprintf(msg, UCI_MSG, "component resource: no tunable %s", name), 1;
    }
    if (b->i_scale < 0) return snprintf(msg, UCI_MSG, "component resource: no loss_scale"), 1;
    const double *d = uci_f64(res, "domain", 6, msg);
    if (!d) return 1;
    memcpy(b->domain, d, sizeof b->domain);
    int rmax = 0;
    for (int h = 0; h < 2; h++) {
        char name[32];
        snprintf(name, sizeof name, "h%d_qu_dev", h);
        const UciRecord *rq = uci_find(res, name);
        if (!rq || rq->ndim != 2 || rq->shape[0] != 4 || rq->shape[1] < 1 || rq->shape[1] > 10000) return snprintf(msg, UCI_MSG, "record %s missing", name), 1;
        int r = b->r[h] = (int)rq->shape[1];
        rmax = r > rmax ? r : rmax;
        for (int k = 0; k < 9; k++) {
            uint64_t want = k < 3 ? 16 : k < 6 ? (uint64_t)4 * r : (uint64_t)r * r;
            snprintf(name, sizeof name, "h%d_%s", h, BUSHING_MATRICES[k]);
            if (!(b->h[h][k] = uci_f64(res, name, want, msg))) return 1;
        }
    }
    b->work = (cplx *)malloc(((size_t)rmax * rmax + 8 * (size_t)rmax + 64) * sizeof(cplx)); /* also 2 r^2 + r
                                                                                          doubles for a spectrum */
    if (!b->work) return snprintf(msg, UCI_MSG, "out of memory"), 1;
    return 0;
}

static void release(UciComponent *c) {
    variants_free(c);
    free(B(c)->work);
}

const UciKind uci_bushing_kind = {"bushing", init, release, problem, NULL, line, set_variants};
