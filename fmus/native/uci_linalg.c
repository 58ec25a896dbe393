/* The linear algebra the kinds share (uci_linalg.h). */
#include "uci_linalg.h"

/* -- dense complex LU (partial pivoting), A (n x n, row-major) X = B (n x nrhs), B overwritten ---------- */

int uci_lu_solve(cplx *A, int n, cplx *B, int nrhs) {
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

/* -- eigen-decomposition of a real symmetric matrix ---------------------------------------------------- */

/* Householder reduction to tridiagonal form and the implicit QL method (EISPACK tred2/tql2, as in the
   public-domain JAMA library). */
int uci_symmetric_eigen(double *V, int n, double *d, double *e) {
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
