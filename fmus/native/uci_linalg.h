/* Complex arithmetic, a dense complex LU solve and a real symmetric eigensolver: what the kinds' kernels
 * share (uci_linalg.c). Complex numbers by hand: C99's complex.h is not available in every C compiler
 * (MSVC), and GCC's complex multiply calls a library routine per product unless told otherwise. */
#ifndef UCI_LINALG_H
#define UCI_LINALG_H

#include <math.h>

#include "uci_prefix.h"

/* An old glibc baseline: built on a new glibc, log, pow (2.29) and hypot (2.35) bind to their newest
   symbol versions and the binary refuses to load on RHEL 8/9 or Ubuntu 20.04. The original versions
   (x86-64: GLIBC_2.2.5, aarch64: GLIBC_2.17) compute the same functions; no symbol newer than GLIBC_2.17
   remains (tests/test_fmi_conformance.py checks with objdump). Only where the FMU's own build asks for it
   (UCI_GLIBC_BASELINE): a host compiling sources/, perhaps statically, gets its own libm's symbols. Every
   file that calls libm includes this header, so every reference is bound alike. */
#if defined(__GLIBC__) && defined(UCI_GLIBC_BASELINE)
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

#define UCI_PI 3.14159265358979323846

typedef struct {
    double re, im;
} cplx;

static inline cplx C(double re, double im) {
    cplx z;
    z.re = re, z.im = im;
    return z;
}
static inline cplx cadd(cplx a, cplx b) { return C(a.re + b.re, a.im + b.im); }
static inline cplx csub(cplx a, cplx b) { return C(a.re - b.re, a.im - b.im); }
static inline cplx cmul(cplx a, cplx b) { return C(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re); }
static inline cplx cscale(cplx a, double s) { return C(a.re * s, a.im * s); }
static inline cplx cdiv(cplx a, cplx b) { /* Smith's algorithm, as numpy */
    if (fabs(b.re) >= fabs(b.im)) {
        double r = b.im / b.re, d = b.re + b.im * r;
        return C((a.re + a.im * r) / d, (a.im - a.re * r) / d);
    } else {
        double r = b.re / b.im, d = b.re * r + b.im;
        return C((a.re * r + a.im) / d, (a.im * r - a.re) / d);
    }
}
static inline cplx rdivc(double a, cplx b) { return cdiv(C(a, 0.0), b); }
static inline double cabs_(cplx z) { return hypot(z.re, z.im); }

/* A (n x n, row-major) X = B (n x nrhs), B overwritten, A destroyed (partial pivoting); 1 if singular */
int uci_lu_solve(cplx *A, int n, cplx *B, int nrhs);
/* A = V diag(d) V^T for a real symmetric n x n matrix: V holds A on entry and the orthonormal eigenvectors
   (columns) on return, d the eigenvalues (unsorted), e n doubles of work; 1 if it did not converge */
int uci_symmetric_eigen(double *V, int n, double *d, double *e);

#endif
