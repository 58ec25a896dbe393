/* A UCI component's resource file and its frequency lines, in C99 (the native FMU's core).
 *
 * The resource file is the one the pythonfmu FMUs carry (fmus/runtime.py describes it); the kernels follow
 * components/evaluation.py operation by operation: the reduced block form of thesis Eq 4.10 condensed to
 * D, T (Eq 5.1), D(f) tables interpolated linearly, and the reduced rubber bushing with the rubber models
 * (constant loss, fractional Zener, DMA table). Conventions: SI units, DOFs [ux, uy, uz, rx, ry, rz] per
 * interface, time dependence exp(+i omega t), F = D U + T.
 */
#ifndef UCI_COMPONENT_H
#define UCI_COMPONENT_H

#include <stddef.h>
#include <stdint.h>

#define UCI_MSG 512

/* Source-code FMUs: with FMI2_FUNCTION_PREFIX (FMI 2.0 §2.1.1, set by a host that links several FMUs'
   sources into one binary) the core's entry points carry the same prefix as the fmi2 functions, so two of
   our FMUs' sources link together; everything else in the sources is static. */
#ifdef FMI2_FUNCTION_PREFIX
#define UCI_PASTE_(a, b) a##b
#define UCI_PASTE(a, b) UCI_PASTE_(a, b)
#define uci_resource_load UCI_PASTE(FMI2_FUNCTION_PREFIX, uci_resource_load)
#define uci_resource_free UCI_PASTE(FMI2_FUNCTION_PREFIX, uci_resource_free)
#define uci_component_init UCI_PASTE(FMI2_FUNCTION_PREFIX, uci_component_init)
#define uci_component_free UCI_PASTE(FMI2_FUNCTION_PREFIX, uci_component_free)
#define uci_set_tunable UCI_PASTE(FMI2_FUNCTION_PREFIX, uci_set_tunable)
#define uci_set_load UCI_PASTE(FMI2_FUNCTION_PREFIX, uci_set_load)
#define uci_set_variants UCI_PASTE(FMI2_FUNCTION_PREFIX, uci_set_variants)
#define uci_line UCI_PASTE(FMI2_FUNCTION_PREFIX, uci_line)
#endif

/* complex numbers by hand: C99's complex.h is not available in every C compiler (MSVC), and GCC's complex
   multiply calls a library routine per product unless told otherwise */
typedef struct {
    double re, im;
} cplx;

typedef struct {
    char name[32];
    uint32_t type; /* 1 float64, 2 int64, 3 text */
    uint32_t ndim;
    uint64_t shape[4];
    uint64_t nbytes;
    const unsigned char *data;
} UciRecord;

typedef struct {
    unsigned char *buf;
    size_t size;
    UciRecord *records;
    uint32_t count;
} UciResource;

enum { UCI_REDUCED = 0, UCI_BUSHING = 1, UCI_TABLE = 2 };
enum { UCI_CONSTANT_LOSS = 0, UCI_FRACTIONAL_ZENER = 1, UCI_TABULATED = 2 };

typedef struct {
    int kind, n, n_if, n_loads, n_tun;
    double f_lo, f_hi;
    char **tun_names, **load_names, **iface_names;
    double *tun_values;
    const double *iface_ref, *iface_axes;
    int load; /* current load case, -1: none */
    /* reduced */
    int m, se_full;
    const double *S_bb, *Se_bb0, *W_bb, *Se_bi0, *W_bi, *omega2, *Se_ii0, *loads, *loads_im; /* loads_im: NULL if real */
    double *Se_bb, *Se_bi, *Se_ii;
    /* bushing */
    int rubber, n_table, r[2], i_scale, i_rubber[6];
    const double *table, *h[2][9];
    double domain[6];
    /* table */
    int nf;
    const double *f_table, *D_re, *D_im, *T_re, *T_im;
    /* bushing, rubber variants (uci_set_variants): per-line spectra for the current bulk modulus and density */
    int variants, n_cached, last;
    double cache_bulk, cache_rho;
    double *Li[2], *Vt[2], *Mt[2]; /* per harmonic, r x r, made on first use */
    double *cache_f, *cache_data;  /* UCI_CACHE_LINES lines: frequency; per harmonic B_qq, P, Q, lambda */
    int *cache_ok;                 /* 1: the line's spectrum is used, 0: its direct solve (the check failed) */
    double *cache_mu;              /* the smallest |mu1| = |G|/K at which the line's spectrum was checked */
    /* work space */
    cplx *work;
} UciComponent;

#define UCI_CACHE_LINES 4096 /* spectra kept (~5.5 kB each for the shipped bushings); then the cache starts again */

int uci_resource_load(UciResource *res, const char *path, char *msg);
void uci_resource_free(UciResource *res);

int uci_component_init(UciComponent *c, const UciResource *res, char *msg);
void uci_component_free(UciComponent *c);
/* 0: taken; otherwise refused with the reason in msg (nothing changes) */
int uci_set_tunable(UciComponent *c, int k, double value, char *msg);
int uci_set_load(UciComponent *c, int one_based, char *msg);
/* bushing: 1 = many rubber variants on the same lines follow: each line's harmonics are diagonalised once
   for the bulk modulus and density of this moment (another K or rho: the direct solve) and a further shear
   modulus costs a sum instead of an r x r solve; 0 = the direct solve (and the cache is freed). 0 ok. */
int uci_set_variants(UciComponent *c, int on, char *msg);
/* one frequency line: D (n*n, row-major) and T (n); 0 ok, otherwise msg says why */
int uci_line(UciComponent *c, double f, cplx *D, cplx *T, char *msg);

#endif
