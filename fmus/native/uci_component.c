/* The resource file and the frequency-line kernels of a UCI component (see uci_component.h). */
#include "uci_component.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* An old glibc baseline: built on a new glibc, log, pow (2.29) and hypot (2.35) bind to their newest
   symbol versions and the binary refuses to load on RHEL 8/9 or Ubuntu 20.04. The original versions
   (x86-64: GLIBC_2.2.5, aarch64: GLIBC_2.17) compute the same functions; no symbol newer than GLIBC_2.17
   remains (tests/test_fmi_conformance.py checks with objdump). Only where the FMU's own build asks for it
   (UCI_GLIBC_BASELINE): a host compiling sources/, perhaps statically, gets its own libm's symbols. */
#if defined(__GLIBC__) && defined(UCI_GLIBC_BASELINE) /* set by the FMU build, not in sources/ builds */
#if defined(__x86_64__)
__asm__(".symver log,log@GLIBC_2.2.5");
__asm__(".symver pow,pow@GLIBC_2.2.5");
__asm__(".symver hypot,hypot@GLIBC_2.2.5");
#elif defined(__aarch64__)
__asm__(".symver log,log@GLIBC_2.17");
__asm__(".symver pow,pow@GLIBC_2.17");
__asm__(".symver hypot,hypot@GLIBC_2.17");
#endif
#endif

#define PI 3.14159265358979323846

static cplx C(double re, double im) {
    cplx z;
    z.re = re, z.im = im;
    return z;
}
static cplx cadd(cplx a, cplx b) { return C(a.re + b.re, a.im + b.im); }
static cplx csub(cplx a, cplx b) { return C(a.re - b.re, a.im - b.im); }
static cplx cmul(cplx a, cplx b) { return C(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re); }
static cplx cscale(cplx a, double s) { return C(a.re * s, a.im * s); }
static cplx cdiv(cplx a, cplx b) { /* Smith's algorithm, as numpy */
    if (fabs(b.re) >= fabs(b.im)) {
        double r = b.im / b.re, d = b.re + b.im * r;
        return C((a.re + a.im * r) / d, (a.im - a.re * r) / d);
    } else {
        double r = b.re / b.im, d = b.re * r + b.im;
        return C((a.re * r + a.im) / d, (a.im * r - a.re) / d);
    }
}
static cplx rdivc(double a, cplx b) { return cdiv(C(a, 0.0), b); }
static double cabs_(cplx z) { return hypot(z.re, z.im); }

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

/* -- the resource file ------------------------------------------------------------------------------- */

static uint64_t rd_u64(const unsigned char *p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

static uint32_t rd_u32(const unsigned char *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* The resource path is UTF-8 (a decoded file URI): Windows' fopen reads it in the ANSI code page, so there
   it goes through UTF-16 and _wfopen (a folder with a non-ASCII name). */
#ifdef _WIN32
#include <windows.h>
static FILE *open_utf8(const char *path) {
    int n = MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, NULL, 0);
    if (n <= 0) return NULL;
    wchar_t *w = (wchar_t *)malloc(sizeof(wchar_t) * (size_t)n);
    if (!w) return NULL;
    FILE *fh = MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, w, n) > 0 ? _wfopen(w, L"rb") : NULL;
    free(w);
    return fh;
}
#else
static FILE *open_utf8(const char *path) { return fopen(path, "rb"); }
#endif

int uci_resource_load(UciResource *res, const char *path, char *msg) {
    memset(res, 0, sizeof(*res));
    FILE *fh = open_utf8(path);
    if (!fh) {
        snprintf(msg, UCI_MSG, "cannot open the component resource %s", path);
        return 1;
    }
    fseek(fh, 0, SEEK_END);
    long size = ftell(fh);
    fseek(fh, 0, SEEK_SET);
    res->buf = (unsigned char *)malloc(size > 0 ? (size_t)size : 1);
    if (!res->buf || size < 16 || fread(res->buf, 1, (size_t)size, fh) != (size_t)size) {
        fclose(fh);
        snprintf(msg, UCI_MSG, "cannot read the component resource %s", path);
        return 1;
    }
    fclose(fh);
    res->size = (size_t)size;
    if (memcmp(res->buf, "UCIRES01", 8) != 0) {
        snprintf(msg, UCI_MSG, "%s is not a UCI component resource (bad magic)", path);
        return 1;
    }
    uint64_t count = rd_u64(res->buf + 8);
    if (count > 100000) {
        snprintf(msg, UCI_MSG, "%s: implausible record count", path);
        return 1;
    }
    res->records = (UciRecord *)calloc(count ? count : 1, sizeof(UciRecord));
    res->count = (uint32_t)count;
    size_t pos = 16;
    for (uint64_t k = 0; k < count; k++) {
        if (pos + 80 > res->size) {
            snprintf(msg, UCI_MSG, "%s is truncated", path);
            return 1;
        }
        UciRecord *r = &res->records[k];
        memcpy(r->name, res->buf + pos, 32);
        r->name[31] = 0;
        r->type = rd_u32(res->buf + pos + 32);
        r->ndim = rd_u32(res->buf + pos + 36);
        for (int d = 0; d < 4; d++) r->shape[d] = rd_u64(res->buf + pos + 40 + 8 * d);
        r->nbytes = rd_u64(res->buf + pos + 72);
        pos += 80;
        if (r->nbytes > res->size - pos) {
            snprintf(msg, UCI_MSG, "%s is truncated (record %s)", path, r->name);
            return 1;
        }
        r->data = res->buf + pos;
        pos += (size_t)((r->nbytes + 7) / 8 * 8);
    }
    return 0;
}

void uci_resource_free(UciResource *res) {
    free(res->records);
    free(res->buf);
    memset(res, 0, sizeof(*res));
}

static const UciRecord *find(const UciResource *res, const char *name) {
    for (uint32_t k = 0; k < res->count; k++)
        if (strcmp(res->records[k].name, name) == 0) return &res->records[k];
    return NULL;
}

static uint64_t count_of(const UciRecord *r) {
    uint64_t n = 1;
    for (uint32_t d = 0; d < r->ndim; d++) n *= r->shape[d];
    return n;
}

static const double *f64(const UciResource *res, const char *name, uint64_t want, char *msg) {
    const UciRecord *r = find(res, name);
    if (!r || r->type != 1 || (want && count_of(r) != want)) {
        snprintf(msg, UCI_MSG, "component resource: record %s missing or of the wrong size", name);
        return NULL;
    }
    return (const double *)r->data;
}

static char *text(const UciResource *res, const char *name, char *msg) {
    const UciRecord *r = find(res, name);
    if (!r || r->type != 3) {
        snprintf(msg, UCI_MSG, "component resource: text record %s missing", name);
        return NULL;
    }
    char *s = (char *)malloc(r->nbytes + 1);
    memcpy(s, r->data, r->nbytes);
    s[r->nbytes] = 0;
    return s;
}

/* split a "\n"-joined list into count strings (the list itself is kept as the storage) */
static char **split(char *s, int *count) {
    int n = (*s) ? 1 : 0;
    for (char *p = s; *p; p++) n += *p == '\n';
    char **out = (char **)calloc(n ? n : 1, sizeof(char *));
    int k = 0;
    out[0] = s; /* also for no names: freed with out[0] */
    if (n) {
        k++;
        for (char *p = s; *p; p++)
            if (*p == '\n') {
                *p = 0;
                out[k++] = p + 1;
            }
    }
    *count = n;
    return out;
}

static int index_of(char **names, int n, const char *name) {
    for (int k = 0; k < n; k++)
        if (strcmp(names[k], name) == 0) return k;
    return -1;
}

/* -- dense complex LU (partial pivoting), A (n x n, row-major) X = B (n x nrhs), B overwritten ---------- */

static int lu_solve(cplx *A, int n, cplx *B, int nrhs) {
    for (int k = 0; k < n; k++) {
        int p = k;
        double best = cabs_(A[k * n + k]);
        for (int i = k + 1; i < n; i++)
            if (cabs_(A[i * n + k]) > best) best = cabs_(A[i * n + k]), p = i;
        if (best == 0.0) return 1;
        if (p != k) {
            for (int j = 0; j < n; j++) {
                cplx t = A[k * n + j];
                A[k * n + j] = A[p * n + j];
                A[p * n + j] = t;
            }
            for (int j = 0; j < nrhs; j++) {
                cplx t = B[k * nrhs + j];
                B[k * nrhs + j] = B[p * nrhs + j];
                B[p * nrhs + j] = t;
            }
        }
        cplx piv = A[k * n + k];
        for (int i = k + 1; i < n; i++) {
            cplx l = cdiv(A[i * n + k], piv);
            if (l.re == 0.0 && l.im == 0.0) continue;
            for (int j = k + 1; j < n; j++) A[i * n + j] = csub(A[i * n + j], cmul(l, A[k * n + j]));
            for (int j = 0; j < nrhs; j++) B[i * nrhs + j] = csub(B[i * nrhs + j], cmul(l, B[k * nrhs + j]));
        }
    }
    for (int k = n - 1; k >= 0; k--) {
        for (int j = 0; j < nrhs; j++) {
            cplx acc = B[k * nrhs + j];
            for (int i = k + 1; i < n; i++) acc = csub(acc, cmul(A[k * n + i], B[i * nrhs + j]));
            B[k * nrhs + j] = cdiv(acc, A[k * n + k]);
        }
    }
    return 0;
}

/* -- rubber ------------------------------------------------------------------------------------------- */

static double rubber_value(const UciComponent *c, int k) { return c->tun_values[c->i_rubber[k]]; }

static cplx shear_modulus(const UciComponent *c, const double *v, double f) {
    if (c->rubber == UCI_CONSTANT_LOSS) return C(v[0], v[0] * v[1]);
    if (c->rubber == UCI_FRACTIONAL_ZENER) { /* (i w tau)^alpha = (w tau)^alpha e^{i alpha pi/2} */
        double x = 2.0 * PI * f * v[2], a = x > 0 ? pow(x, v[3]) : 0.0;
        cplx s = C(a * cos(v[3] * PI / 2), a * sin(v[3] * PI / 2));
        return cdiv(C(v[0] + v[1] * s.re, v[1] * s.im), C(1.0 + s.re, s.im));
    }
    /* tabulated: G', G'' linear in log f between table lines (clamped at the ends) */
    const double *ft = c->table, *g1 = c->table + c->n_table, *g2 = c->table + 2 * c->n_table;
    int n = c->n_table;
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
                        "w^2 rho/|G*| <= %.4g 1/m^2)", p1 * 180 / PI, d[2] * 180 / PI, d[3] * 180 / PI, d[5]), msg;
    if (a2 > d[4] * (1 + 1e-12))
        return snprintf(msg, UCI_MSG, "w^2 rho/|G*| = %.4g 1/m^2 above %.4g (frequency or density too high, or "
                        "modulus too low)", a2, d[4]), msg;
    return NULL;
}

/* -- the component --------------------------------------------------------------------------------- */

int uci_component_init(UciComponent *c, const UciResource *res, char *msg) {
    memset(c, 0, sizeof(*c));
    c->load = -1;
    char *kind = text(res, "kind", msg);
    if (!kind) return 1;
    c->kind = strcmp(kind, "reduced") == 0 ? UCI_REDUCED : strcmp(kind, "bushing") == 0 ? UCI_BUSHING
              : strcmp(kind, "table") == 0 ? UCI_TABLE : -1;
    free(kind);
    if (c->kind < 0) return snprintf(msg, UCI_MSG, "component resource: unknown kind"), 1;
    const UciRecord *rn = find(res, "n_dofs");
    if (!rn || rn->type != 2) return snprintf(msg, UCI_MSG, "component resource: n_dofs missing"), 1;
    c->n = (int)*(const int64_t *)rn->data;
    int n = c->n;
    char *s;
    if (!(s = text(res, "iface_names", msg))) return 1;
    c->iface_names = split(s, &c->n_if);
    if (6 * c->n_if != n) return snprintf(msg, UCI_MSG, "component resource: %d interfaces for %d DOFs", c->n_if, n), 1;
    if (!(c->iface_ref = f64(res, "iface_ref", 3 * c->n_if, msg))) return 1;
    if (!(c->iface_axes = f64(res, "iface_axes", 9 * c->n_if, msg))) return 1;
    if (!(s = text(res, "load_names", msg))) return 1;
    c->load_names = split(s, &c->n_loads);
    if (c->n_loads) c->load = 0;
    if (!(s = text(res, "tunable_names", msg))) return 1;
    c->tun_names = split(s, &c->n_tun);
    const double *tv = f64(res, "tunable_values", c->n_tun, msg);
    if (c->n_tun && !tv) return 1;
    c->tun_values = (double *)malloc((c->n_tun ? c->n_tun : 1) * sizeof(double));
    memcpy(c->tun_values, tv, c->n_tun * sizeof(double));
    const double *fr = f64(res, "f_range", 2, msg);
    if (!fr) return 1;
    c->f_lo = fr[0], c->f_hi = fr[1];
    size_t work = 16;
    if (c->kind == UCI_REDUCED) {
        const UciRecord *ro = find(res, "omega2"), *rs = find(res, "Se_ii");
        if (!ro || !rs) return snprintf(msg, UCI_MSG, "component resource: omega2/Se_ii missing"), 1;
        int m = c->m = (int)count_of(ro);
        c->se_full = rs->ndim == 2;
        if (!(c->S_bb = f64(res, "S_bb", (uint64_t)n * n, msg)) || !(c->Se_bb0 = f64(res, "Se_bb", (uint64_t)n * n, msg)) ||
            !(c->W_bb = f64(res, "W_bb", (uint64_t)n * n, msg)) || !(c->Se_bi0 = f64(res, "Se_bi", (uint64_t)n * m, msg)) ||
            !(c->W_bi = f64(res, "W_bi", (uint64_t)n * m, msg)) || !(c->omega2 = f64(res, "omega2", m, msg)) ||
            !(c->Se_ii0 = f64(res, "Se_ii", c->se_full ? (uint64_t)m * m : (uint64_t)m, msg)))
            return 1;
        if (c->n_loads && !(c->loads = f64(res, "loads", (uint64_t)c->n_loads * (n + m), msg))) return 1;
        if (c->n_loads && find(res, "loads_im") && /* complex load vectors (an operational load with phase) */
            !(c->loads_im = f64(res, "loads_im", (uint64_t)c->n_loads * (n + m), msg))) return 1;
        c->Se_bb = (double *)malloc(sizeof(double) * (n * n + 1));
        c->Se_bi = (double *)malloc(sizeof(double) * (n * m + 1));
        c->Se_ii = (double *)malloc(sizeof(double) * ((c->se_full ? m * m : m) + 1));
        int k = index_of(c->tun_names, c->n_tun, "loss_scale");
        if (k < 0) return snprintf(msg, UCI_MSG, "component resource: no loss_scale"), 1;
        if (uci_set_tunable(c, k, c->tun_values[k], msg)) return 1;
        work = 2 * (size_t)n * m + m + (c->se_full ? (size_t)m * m + (size_t)m * n : 0) + 16;
    } else if (c->kind == UCI_BUSHING) {
        char *model = text(res, "rubber_model", msg);
        if (!model) return 1;
        c->rubber = strcmp(model, "constant_loss") == 0 ? UCI_CONSTANT_LOSS
                    : strcmp(model, "fractional_zener") == 0 ? UCI_FRACTIONAL_ZENER
                    : strcmp(model, "tabulated") == 0 ? UCI_TABULATED : -1;
        free(model);
        if (c->rubber < 0) return snprintf(msg, UCI_MSG, "component resource: unknown rubber model"), 1;
        if (c->rubber == UCI_TABULATED) {
            const UciRecord *rt = find(res, "rubber_table");
            if (!rt || rt->ndim != 2 || rt->shape[0] != 3) return snprintf(msg, UCI_MSG, "rubber_table missing"), 1;
            c->table = (const double *)rt->data;
            c->n_table = (int)rt->shape[1];
        }
        c->i_scale = index_of(c->tun_names, c->n_tun, "loss_scale");
        for (int k = 0; k < RUBBER_COUNT[c->rubber]; k++) {
            char name[64];
            snprintf(name, sizeof name, "rubber.%s", RUBBER_NAMES[c->rubber][k]);
            c->i_rubber[k] = index_of(c->tun_names, c->n_tun, name);
            if (c->i_rubber[k] < 0) return snprintf(msg, UCI_MSG, "component resource: no tunable %s", name), 1;
        }
        if (c->i_scale < 0) return snprintf(msg, UCI_MSG, "component resource: no loss_scale"), 1;
        const double *d = f64(res, "domain", 6, msg);
        if (!d) return 1;
        memcpy(c->domain, d, sizeof c->domain);
        int rmax = 0;
        for (int h = 0; h < 2; h++) {
            char name[32];
            snprintf(name, sizeof name, "h%d_qu_dev", h);
            const UciRecord *rq = find(res, name);
            if (!rq || rq->ndim != 2 || rq->shape[0] != 4) return snprintf(msg, UCI_MSG, "record %s missing", name), 1;
            int r = c->r[h] = (int)rq->shape[1];
            rmax = r > rmax ? r : rmax;
            for (int k = 0; k < 9; k++) {
                uint64_t want = k < 3 ? 16 : k < 6 ? (uint64_t)4 * r : (uint64_t)r * r;
                snprintf(name, sizeof name, "h%d_%s", h, BUSHING_MATRICES[k]);
                if (!(c->h[h][k] = f64(res, name, want, msg))) return 1;
            }
        }
        work = (size_t)rmax * rmax + 8 * (size_t)rmax + 64; /* also 2 r^2 + r doubles for a line's spectrum */
    } else {
        const UciRecord *rf = find(res, "f_table");
        if (!rf) return snprintf(msg, UCI_MSG, "component resource: f_table missing"), 1;
        c->nf = (int)count_of(rf);
        c->f_table = (const double *)rf->data;
        if (!(c->D_re = f64(res, "D_re", (uint64_t)c->nf * n * n, msg)) ||
            !(c->D_im = f64(res, "D_im", (uint64_t)c->nf * n * n, msg)))
            return 1;
        if (find(res, "T_re")) {
            if (!(c->T_re = f64(res, "T_re", (uint64_t)c->nf * n, msg)) || !(c->T_im = f64(res, "T_im", (uint64_t)c->nf * n, msg)))
                return 1;
        }
    }
    c->work = (cplx *)malloc(work * sizeof(cplx));
    return 0;
}

void uci_component_free(UciComponent *c) {
    if (c->tun_names) free(c->tun_names[0]), free(c->tun_names);
    if (c->load_names) free(c->load_names[0]), free(c->load_names);
    if (c->iface_names) free(c->iface_names[0]), free(c->iface_names);
    free(c->tun_values);
    free(c->Se_bb), free(c->Se_bi), free(c->Se_ii);
    free(c->work);
    variants_free(c);
    memset(c, 0, sizeof(*c));
}

static const char *bushing_problem(const UciComponent *c, const double *v, double scale, char *msg) {
    /* admissibility only: the validated domain is checked per line, where the rubber is used */
    const char *why = rubber_problem(c->rubber, v, msg);
    if (why) return why;
    if (!(isfinite(scale) && scale >= 0))
        return snprintf(msg, UCI_MSG, "loss_scale=%g must be >= 0 (a negative one is active)", scale), msg;
    return NULL;
}

int uci_set_tunable(UciComponent *c, int k, double value, char *msg) {
    if (k < 0 || k >= c->n_tun) return snprintf(msg, UCI_MSG, "not a tunable parameter"), 1;
    if (c->kind == UCI_BUSHING) {
        double v[6], old = c->tun_values[k];
        c->tun_values[k] = value;
        for (int j = 0; j < RUBBER_COUNT[c->rubber]; j++) v[j] = rubber_value(c, j);
        const char *why = bushing_problem(c, v, c->tun_values[c->i_scale], msg);
        if (why) {
            c->tun_values[k] = old;
            return 1;
        }
        return 0;
    }
    if (!(isfinite(value) && value >= 0))
        return snprintf(msg, UCI_MSG, "loss_scale=%g must be >= 0 (a negative one is active)", value), 1;
    c->tun_values[k] = value;
    if (c->kind == UCI_REDUCED) {
        int n = c->n, m = c->m, mm = c->se_full ? m * m : m;
        for (int i = 0; i < n * n; i++) c->Se_bb[i] = value != 1.0 ? value * c->Se_bb0[i] : c->Se_bb0[i];
        for (int i = 0; i < n * m; i++) c->Se_bi[i] = value != 1.0 ? value * c->Se_bi0[i] : c->Se_bi0[i];
        for (int i = 0; i < mm; i++) c->Se_ii[i] = value != 1.0 ? value * c->Se_ii0[i] : c->Se_ii0[i];
    }
    return 0;
}

int uci_set_load(UciComponent *c, int one_based, char *msg) {
    if (one_based < 1 || one_based > c->n_loads)
        return snprintf(msg, UCI_MSG, "load_case = %d refused: the component has %d load case(s)", one_based, c->n_loads), 1;
    c->load = one_based - 1;
    return 0;
}

static int reduced_line(UciComponent *c, double f, cplx *D, cplx *T, char *msg) {
    int n = c->n, m = c->m;
    double w2 = pow(2 * PI * f, 2);
    cplx *A = c->work, *Y = A + (size_t)n * m; /* A_bi (n x m), Y = A_bi A_ii^-1 (n x m) */
    const double *g = c->load >= 0 ? c->loads + (size_t)c->load * (n + m) : NULL;
    const double *gi = c->load >= 0 && c->loads_im ? c->loads_im + (size_t)c->load * (n + m) : NULL;
    for (int i = 0; i < n * m; i++) A[i] = C(-w2 * c->W_bi[i], c->Se_bi[i]);
    if (m && !c->se_full) { /* A_ii diagonal: one reciprocal per mode */
        cplx *inv = Y + (size_t)n * m;
        for (int k = 0; k < m; k++) inv[k] = rdivc(1.0, C(c->omega2[k] - w2, c->Se_ii[k]));
        for (int i = 0; i < n; i++)
            for (int k = 0; k < m; k++) Y[i * m + k] = cmul(A[i * m + k], inv[k]);
    } else if (m) {
        cplx *Aii = Y + (size_t)n * m, *X = Aii + (size_t)m * m; /* A_ii X = A_bi^T */
        for (int i = 0; i < m; i++)
            for (int j = 0; j < m; j++) Aii[i * m + j] = C(i == j ? c->omega2[i] - w2 : 0.0, c->Se_ii[i * m + j]);
        for (int k = 0; k < m; k++)
            for (int i = 0; i < n; i++) X[k * n + i] = A[i * m + k];
        if (lu_solve(Aii, m, X, n)) return snprintf(msg, UCI_MSG, "singular inner block at %g Hz", f), 1;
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
            D[i * n + j] = C(c->S_bb[i * n + j] - w2 * c->W_bb[i * n + j] - re, c->Se_bb[i * n + j] - im);
            D[j * n + i] = D[i * n + j];
        }
        cplx acc = C(0.0, 0.0); /* T = -(g_b - Y g_i), g complex where loads_im is given */
        if (g && m)
            for (int k = 0; k < m; k++) acc = cadd(acc, cmul(Y[i * m + k], C(g[n + k], gi ? gi[n + k] : 0.0)));
        T[i] = C(-((g ? g[i] : 0.0) - acc.re), -((gi ? gi[i] : 0.0) - acc.im));
    }
    return 0;
}

static int table_line(UciComponent *c, double f, cplx *D, cplx *T, char *msg) {
    int n = c->n, nf = c->nf;
    const double *ft = c->f_table;
    if (f < ft[0] * (1 - 1e-12) || f > ft[nf - 1] * (1 + 1e-12))
        return snprintf(msg, UCI_MSG, "%g Hz is outside the table %g-%g Hz", f, ft[0], ft[nf - 1]), 1;
    double x = f < ft[0] ? ft[0] : (f > ft[nf - 1] ? ft[nf - 1] : f);
    int k = 0;
    while (k < nf - 1 && ft[k + 1] <= x) k++; /* searchsorted(right) - 1 */
    if (k > nf - 2) k = nf - 2;
    double w = (x - ft[k]) / (ft[k + 1] - ft[k]);
    for (int i = 0; i < n * n; i++) {
        size_t a = (size_t)k * n * n + i, b = a + (size_t)n * n;
        D[i] = C((1 - w) * c->D_re[a] + w * c->D_re[b], (1 - w) * c->D_im[a] + w * c->D_im[b]);
    }
    for (int i = 0; i < n; i++) {
        size_t a = (size_t)k * n + i, b = a + n;
        T[i] = (c->load >= 0 && c->T_re) ? C((1 - w) * c->T_re[a] + w * c->T_re[b], (1 - w) * c->T_im[a] + w * c->T_im[b])
                                         : C(0.0, 0.0);
    }
    return 0;
}

static void bushing_harmonic(const UciComponent *c, int h, cplx mu1, cplx mu2, cplx G, cplx *work, cplx *Dh) {
    int r = c->r[h];
    const double *const *M = c->h[h];
    cplx *Auu = work, *X = work + (size_t)r * r, *Aqu = X + 4 * (size_t)r, Aqq[16];
    cplx inv1 = rdivc(1.0, mu1);
    /* A = A_dev - mu2 M + V / mu1 */
    for (int i = 0; i < 16; i++) Aqq[i] = cadd(csub(C(M[0][i], 0.0), cscale(mu2, M[1][i])), cscale(inv1, M[2][i]));
    for (int i = 0; i < 4 * r; i++) Aqu[i] = cadd(csub(C(M[3][i], 0.0), cscale(mu2, M[4][i])), cscale(inv1, M[5][i]));
    for (int i = 0; i < r * r; i++) Auu[i] = cadd(csub(C(M[6][i], 0.0), cscale(mu2, M[7][i])), cscale(inv1, M[8][i]));
    for (int k = 0; k < r; k++)
        for (int j = 0; j < 4; j++) X[k * 4 + j] = Aqu[j * r + k];
    lu_solve(Auu, r, X, 4);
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

/* -- rubber variants: the harmonics diagonalised per line (components/evaluation.py bushing_spectrum) -------- */

/* eigen-decomposition of a real symmetric n x n matrix: V (row-major) holds A on entry and the orthonormal
   eigenvectors (columns) on return, w the eigenvalues (unsorted), e n doubles of work; A = V diag(w) V^T.
   Householder reduction to tridiagonal form and the implicit QL method (EISPACK tred2/tql2, as in the
   public-domain JAMA library). Returns 1 if an eigenvalue did not converge in 60 iterations. */
static int symmetric_eigen(double *V, int n, double *d, double *e) {
    if (n <= 0) return 0;
    for (int j = 0; j < n; j++) d[j] = V[(n - 1) * n + j];
    for (int i = n - 1; i > 0; i--) {
        double scale = 0.0, h = 0.0;
        for (int k = 0; k < i; k++) scale += fabs(d[k]);
        if (scale == 0.0) {
            e[i] = d[i - 1];
            for (int j = 0; j < i; j++) {
                d[j] = V[(i - 1) * n + j];
                V[i * n + j] = 0.0;
                V[j * n + i] = 0.0;
            }
        } else {
            for (int k = 0; k < i; k++) {
                d[k] /= scale;
                h += d[k] * d[k];
            }
            double f = d[i - 1], g = sqrt(h);
            if (f > 0) g = -g;
            e[i] = scale * g;
            h -= f * g;
            d[i - 1] = f - g;
            for (int j = 0; j < i; j++) e[j] = 0.0;
            for (int j = 0; j < i; j++) {
                f = d[j];
                V[j * n + i] = f;
                g = e[j] + V[j * n + j] * f;
                for (int k = j + 1; k <= i - 1; k++) {
                    g += V[k * n + j] * d[k];
                    e[k] += V[k * n + j] * f;
                }
                e[j] = g;
            }
            f = 0.0;
            for (int j = 0; j < i; j++) {
                e[j] /= h;
                f += e[j] * d[j];
            }
            double hh = f / (h + h);
            for (int j = 0; j < i; j++) e[j] -= hh * d[j];
            for (int j = 0; j < i; j++) {
                f = d[j], g = e[j];
                for (int k = j; k <= i - 1; k++) V[k * n + j] -= f * e[k] + g * d[k];
                d[j] = V[(i - 1) * n + j];
                V[i * n + j] = 0.0;
            }
        }
        d[i] = h;
    }
    for (int i = 0; i < n - 1; i++) { /* accumulate the transformations */
        V[(n - 1) * n + i] = V[i * n + i];
        V[i * n + i] = 1.0;
        double h = d[i + 1];
        if (h != 0.0) {
            for (int k = 0; k <= i; k++) d[k] = V[k * n + i + 1] / h;
            for (int j = 0; j <= i; j++) {
                double g = 0.0;
                for (int k = 0; k <= i; k++) g += V[k * n + i + 1] * V[k * n + j];
                for (int k = 0; k <= i; k++) V[k * n + j] -= g * d[k];
            }
        }
        for (int k = 0; k <= i; k++) V[k * n + i + 1] = 0.0;
    }
    for (int j = 0; j < n; j++) {
        d[j] = V[(n - 1) * n + j];
        V[(n - 1) * n + j] = 0.0;
    }
    V[(n - 1) * n + n - 1] = 1.0;
    e[0] = 0.0;
    /* implicit QL on the tridiagonal (d, e) */
    for (int i = 1; i < n; i++) e[i - 1] = e[i];
    e[n - 1] = 0.0;
    double f = 0.0, tst1 = 0.0, eps = 2.220446049250313e-16;
    for (int l = 0; l < n; l++) {
        tst1 = fmax(tst1, fabs(d[l]) + fabs(e[l]));
        int m = l;
        while (m < n && fabs(e[m]) > eps * tst1) m++;
        if (m > l) {
            int iter = 0;
            do {
                if (++iter > 60) return 1;
                double g = d[l], p = (d[l + 1] - g) / (2.0 * e[l]), r = hypot(p, 1.0);
                if (p < 0) r = -r;
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                double dl1 = d[l + 1], h = g - d[l];
                for (int i = l + 2; i < n; i++) d[i] -= h;
                f += h;
                p = d[m];
                double c = 1.0, c2 = 1.0, c3 = 1.0, el1 = e[l + 1], s = 0.0, s2 = 0.0;
                for (int i = m - 1; i >= l; i--) {
                    c3 = c2, c2 = c, s2 = s;
                    g = c * e[i];
                    h = c * p;
                    r = hypot(p, e[i]);
                    e[i + 1] = s * r;
                    s = e[i] / r;
                    c = p / r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                    for (int k = 0; k < n; k++) {
                        h = V[k * n + i + 1];
                        V[k * n + i + 1] = s * V[k * n + i] + c * h;
                        V[k * n + i] = c * V[k * n + i] - s * h;
                    }
                }
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
            } while (fabs(e[l]) > eps * tst1);
        }
        d[l] += f;
        e[l] = 0.0;
    }
    return 0;
}

static size_t spectrum_size(const UciComponent *c) { return 32 + 9 * (size_t)(c->r[0] + c->r[1]); }

static void variants_free(UciComponent *c) {
    for (int h = 0; h < 2; h++) free(c->Li[h]), free(c->Vt[h]), free(c->Mt[h]), c->Li[h] = c->Vt[h] = c->Mt[h] = NULL;
    free(c->cache_f), free(c->cache_data), free(c->cache_ok), free(c->cache_mu);
    c->cache_f = c->cache_data = c->cache_mu = NULL, c->cache_ok = NULL;
    c->n_cached = c->last = 0;
}

/* A_uu = L L^T (dev, positive definite), Li = L^-1, Vt = Li V Li^T, Mt = Li M Li^T: the standard form of the
   pencil of every line */
static int variants_prepare(UciComponent *c, char *msg) {
    for (int h = 0; h < 2; h++) {
        int r = c->r[h];
        const double *A = c->h[h][6];
        double *L = (double *)calloc((size_t)r * r, sizeof(double)), *Li = (double *)calloc((size_t)r * r, sizeof(double));
        double *X = (double *)malloc((size_t)r * r * sizeof(double));
        c->Li[h] = Li, c->Vt[h] = (double *)malloc((size_t)r * r * sizeof(double)), c->Mt[h] = (double *)malloc((size_t)r * r * sizeof(double));
        if (!L || !Li || !X || !c->Vt[h] || !c->Mt[h]) return free(L), free(X), snprintf(msg, UCI_MSG, "out of memory"), 1;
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
            const double *B = c->h[h][m == 0 ? 8 : 7];
            double *out = m == 0 ? c->Vt[h] : c->Mt[h];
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
    c->cache_f = (double *)malloc(UCI_CACHE_LINES * sizeof(double));
    c->cache_ok = (int *)malloc(UCI_CACHE_LINES * sizeof(int));
    c->cache_mu = (double *)malloc(UCI_CACHE_LINES * sizeof(double));
    c->cache_data = (double *)malloc(UCI_CACHE_LINES * spectrum_size(c) * sizeof(double));
    if (!c->cache_f || !c->cache_ok || !c->cache_mu || !c->cache_data) return snprintf(msg, UCI_MSG, "out of memory"), 1;
    c->n_cached = c->last = 0;
    return 0;
}

int uci_set_variants(UciComponent *c, int on, char *msg) {
    if (c->kind != UCI_BUSHING) return snprintf(msg, UCI_MSG, "rubber_variants: not a bushing"), 1;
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
    double bulk = rubber_value(c, RUBBER_COUNT[c->rubber] - 2), rho = rubber_value(c, RUBBER_COUNT[c->rubber] - 1);
    if (bulk != c->cache_bulk || rho != c->cache_rho) c->n_cached = c->last = 0, c->cache_bulk = bulk, c->cache_rho = rho;
    return 0;
}

/* one line's spectrum for c2 = w^2 rho / K into out: per harmonic B_qq (16), P (4 r), Q (4 r), lambda (r);
   1 if the eigensolver failed */
static int line_spectrum(UciComponent *c, double c2, double *out) {
    for (int h = 0; h < 2; h++) {
        int r = c->r[h];
        const double *const *M = c->h[h];
        double *Bqq = out, *P = out + 16, *Q = P + 4 * r, *lam = Q + 4 * r;
        double *Y = (double *)c->work, *Phi = Y + (size_t)r * r, *e = Phi + (size_t)r * r; /* 2 r^2 + r doubles */
        for (int i = 0; i < r * r; i++) Y[i] = c->Vt[h][i] - c2 * c->Mt[h][i];
        if (symmetric_eigen(Y, r, lam, e)) return 1;
        const double *Li = c->Li[h];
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
    int r = c->r[h];
    const double *Aqq = c->h[h][0], *Bqq = spec, *P = spec + 16, *Q = P + 4 * r, *lam = Q + 4 * r;
    cplx mu1 = cscale(G, 1.0 / bulk), *X = c->work, *wk = X + 4 * (size_t)r;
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
        bushing_harmonic(c, h, mu1, mu2, G, c->work, a);
        spectral_harmonic(c, h, spec, G, bulk, b);
        for (int i = 0; i < 16; i++) {
            err = fmax(err, cabs_(csub(a[i], b[i])));
            ref = fmax(ref, cabs_(a[i]));
        }
        spec += 16 + 9 * c->r[h];
    }
    return err <= 1e-9 * ref;
}

/* line f's spectrum (made on first use, for the K and rho of uci_set_variants), checked against the direct
   solve at the first G and again at any G four times softer than those checked; NULL: the direct solve */
static const double *cached_spectrum(UciComponent *c, double f, double bulk, double rho, cplx mu1, cplx mu2, cplx G) {
    if (bulk != c->cache_bulk || rho != c->cache_rho) return NULL; /* other K or rho: as in process, direct */
    if (c->n_cached == UCI_CACHE_LINES) c->n_cached = c->last = 0;  /* a longer grid: start again */
    size_t size = spectrum_size(c);
    int hit = -1;
    if (c->last + 1 < c->n_cached && c->cache_f[c->last + 1] == f) hit = c->last + 1; /* a sweep, line after line */
    for (int k = 0; hit < 0 && k < c->n_cached; k++)
        if (c->cache_f[k] == f) hit = k;
    double a1 = cabs_(mu1);
    if (hit < 0) {
        hit = c->n_cached++;
        double *spec = c->cache_data + (size_t)hit * size;
        c->cache_f[hit] = f;
        c->cache_ok[hit] = !line_spectrum(c, pow(2 * PI * f, 2) * rho / bulk, spec) &&
                           spectrum_checks(c, spec, bulk, mu1, mu2, G);
        c->cache_mu[hit] = a1;
    } else if (c->cache_ok[hit] && a1 < 0.25 * c->cache_mu[hit]) {
        c->cache_ok[hit] = spectrum_checks(c, c->cache_data + (size_t)hit * size, bulk, mu1, mu2, G);
        c->cache_mu[hit] = a1;
    }
    c->last = hit;
    return c->cache_ok[hit] ? c->cache_data + (size_t)hit * size : NULL;
}

static int bushing_line(UciComponent *c, double f, cplx *D, cplx *T, char *msg) {
    double v[6];
    for (int j = 0; j < RUBBER_COUNT[c->rubber]; j++) v[j] = rubber_value(c, j);
    if (c->rubber == UCI_TABULATED &&
        !(c->table[0] * (1 - 1e-12) <= f && f <= c->table[c->n_table - 1] * (1 + 1e-12)))
        return snprintf(msg, UCI_MSG, "%g Hz is outside the rubber's DMA table", f), 1;
    double bulk = v[RUBBER_COUNT[c->rubber] - 2], rho = v[RUBBER_COUNT[c->rubber] - 1];
    cplx G = shear_modulus(c, v, f);
    G.im *= c->tun_values[c->i_scale];
    cplx mu1 = cscale(G, 1.0 / bulk), mu2 = rdivc(pow(2 * PI * f, 2) * rho, G);
    char why[UCI_MSG];
    if (outside_domain(mu1, mu2, c->domain, why))
        return snprintf(msg, UCI_MSG, "at %g Hz the rubber is outside the reduced bushing's validated range (%s)", f, why), 1;
    cplx D0[16], D1[16];
    const double *spec = c->variants ? cached_spectrum(c, f, bulk, rho, mu1, mu2, G) : NULL;
    if (spec) {
        spectral_harmonic(c, 0, spec, G, bulk, D0);
        spectral_harmonic(c, 1, spec + 16 + 9 * c->r[0], G, bulk, D1);
    } else {
        bushing_harmonic(c, 0, mu1, mu2, G, c->work, D0);
        bushing_harmonic(c, 1, mu1, mu2, G, c->work, D1);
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

int uci_line(UciComponent *c, double f, cplx *D, cplx *T, char *msg) {
    if (!(isfinite(f) && f >= 0)) return snprintf(msg, UCI_MSG, "frequency %g Hz must be >= 0", f), 1;
    if (c->kind == UCI_REDUCED) return reduced_line(c, f, D, T, msg);
    if (c->kind == UCI_TABLE) return table_line(c, f, D, T, msg);
    return bushing_line(c, f, D, T, msg);
}
