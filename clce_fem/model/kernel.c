/* The compiled material kernel of clce-fem: the helix-averaged non-ideal neo-classical energy,
 * its stress and consistent tangent, and model 1's local director minimisation.
 *
 * A line-by-line translation of the NumPy reference in clce_fem/model/tangent.py (`_block`,
 * `_relaxation_rows`), clce_fem/model/material.py (`_pullback`) and clce_fem/model/eigen.py
 * (`smallest_eigenvector`); the maths and the notation are documented there. One call handles N points, each with ns helix samples:
 *
 *   F  (N, 3, 3)   deformation gradients, row-major F[i][J]
 *   n0 (N, ns, 3)  programmed directors
 *   n  (N, ns, 3)  current directors (minimisers of each sample's energy at the same F)
 *   W  (N)         helix-averaged energy density (kPa)
 *   P  (N, 9)      first Piola stress dW/dF (kPa), flattened iJ
 *   C  (N, 81)     consistent tangent d2W/dF2 (kPa), flattened (iJ, kL)
 *
 * With `iso` the energy is evaluated on Fb = J^(-1/3) F and the stress and tangent are pulled
 * back to F (isochoric_response). Loaded by clce_fem/ckernel.py with ctypes; C99, libm only.
 * Units: moduli kPa. */
#include <math.h>
#include <string.h>

#include "kernel.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

double dot3(const double *a, const double *b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* C (9x9) += w a a^T, upper triangle only (block_point mirrors it) */
static void rank_one(double *C, const double *a, double w) {
    for (int p = 0; p < 9; ++p) {
        const double wp = w * a[p];
        if (wp == 0.0) continue;
        for (int q = p; q < 9; ++q) C[9 * p + q] += wp * a[q];
    }
}

/* Orthonormal tangent vectors t1, t2 of the unit sphere at n (director.tangent_basis). */
void tangent_basis(const double *n, double *t1, double *t2) {
    const double a[3] = {fabs(n[0]), fabs(n[1]), fabs(n[2])};
    int k = 0;
    if (a[1] < a[k]) k = 1;
    if (a[2] < a[k]) k = 2;
    for (int i = 0; i < 3; ++i) t1[i] = -n[k] * n[i];
    t1[k] += 1.0;
    const double s = sqrt(dot3(t1, t1));
    for (int i = 0; i < 3; ++i) t1[i] /= s;
    t2[0] = n[1] * t1[2] - n[2] * t1[1];
    t2[1] = n[2] * t1[0] - n[0] * t1[2];
    t2[2] = n[0] * t1[1] - n[1] * t1[0];
}

/* Rows Z0, Z1 with Z^T Z = B^T H^-1 B for a symmetric 2x2 H = [[a, b], [b, d]]: Cholesky where
 * H is safely positive definite, else the spectral form with eigenvalues floored at `floor`. */
static void relaxation_rows(double a, double b, double d, const double *B0, const double *B1,
                            double floor, double *Z0, double *Z1) {
    const double mean = 0.5 * (a + d), half = 0.5 * (a - d), rad = hypot(half, b);
    if (mean - rad > 2 * floor) {
        const double l11 = sqrt(a), l21 = b / l11, l22 = sqrt(d - l21 * l21);
        for (int p = 0; p < 9; ++p) {
            Z0[p] = B0[p] / l11;
            Z1[p] = (B1[p] - l21 * Z0[p]) / l22;
        }
        return;
    }
    /* eigenvector (c, s) of the smaller eigenvalue mean - rad, (-s, c) of the larger */
    const double theta = 0.5 * atan2(-2 * b, -2 * half);
    const double c = cos(theta), s = sin(theta);
    double w0 = mean - rad, w1 = mean + rad;
    w0 = 1.0 / sqrt(w0 > floor ? w0 : floor);
    w1 = 1.0 / sqrt(w1 > floor ? w1 : floor);
    for (int p = 0; p < 9; ++p) {
        Z0[p] = (c * B0[p] + s * B1[p]) * w0;
        Z1[p] = (-s * B0[p] + c * B1[p]) * w1;
    }
}

/* One point of tangent._block: W, P (9) and, with `tangent`, C (81) at F. */
void block_point(int ns, const double *F, const double *n0, const double *n, double mu,
                        double r, double alpha, double mu2, int model2, int tangent, int relax,
                        double *W, double *P, double *C) {
    const double c = 1 - 1 / r, g1 = alpha - c, gd = -alpha - c * (r - 1);
    const double inv = 1.0 / ns, floor = 1e-10 * mu;
    double FF = 0, wsum = 0, g2sum = 0, S[9] = {0}, Nm[9] = {0};
    for (int p = 0; p < 9; ++p) {
        FF += F[p] * F[p];
        P[p] = mu * F[p];
    }
    if (tangent) memset(C, 0, 81 * sizeof(double));
    for (int s = 0; s < ns; ++s) {
        const double *m0 = n0 + 3 * s, *m = n + 3 * s;
        double u[3], v[3], gu[3], xs[3], xF[3] = {0, 0, 0};
        for (int J = 0; J < 3; ++J) u[J] = F[J] * m[0] + F[3 + J] * m[1] + F[6 + J] * m[2];
        for (int i = 0; i < 3; ++i) v[i] = dot3(F + 3 * i, m0);
        const double nv = dot3(m, v), vv = dot3(v, v);
        wsum += (r - 1) * vv + g1 * dot3(u, u) + gd * nv * nv;
        double g = 0;
        for (int J = 0; J < 3; ++J) {
            gu[J] = mu * (g1 * u[J] + gd * nv * m0[J]);
            xs[J] = mu * (r - 1) * v[J];
        }
        if (model2) {
            g = r * vv - (r - 1) * nv * nv - 1;
            g2sum += g * g;
            for (int i = 0; i < 3; ++i) {
                xF[i] = 2 * (r * v[i] - (r - 1) * nv * m[i]);
                xs[i] += mu2 * g * xF[i];
            }
        }
        for (int i = 0; i < 3; ++i)
            for (int J = 0; J < 3; ++J) P[3 * i + J] += inv * (xs[i] * m0[J] + m[i] * gu[J]);
        if (!tangent) continue;
        const double beta = mu * (r - 1) + (model2 ? 2 * mu2 * r * g : 0.0);
        double A[9];
        for (int i = 0; i < 3; ++i)
            for (int J = 0; J < 3; ++J) {
                S[3 * i + J] += inv * beta * m0[i] * m0[J];
                Nm[3 * i + J] += inv * mu * g1 * m[i] * m[J];
                A[3 * i + J] = m[i] * m0[J];
            }
        rank_one(C, A, inv * (mu * gd - (model2 ? 2 * mu2 * (r - 1) * g : 0.0)));
        if (model2) {
            for (int i = 0; i < 3; ++i)
                for (int J = 0; J < 3; ++J) A[3 * i + J] = xF[i] * m0[J];
            rank_one(C, A, inv * mu2);
        }
        if (!relax) continue;
        double t[2][3], Ft[2][3], vt[2], xt[3], xn[2][3], H[2][2], B[2][9], Z[2][9];
        tangent_basis(m, t[0], t[1]);
        for (int a = 0; a < 2; ++a) {
            for (int J = 0; J < 3; ++J)
                Ft[a][J] = t[a][0] * F[J] + t[a][1] * F[3 + J] + t[a][2] * F[6 + J];
            vt[a] = dot3(t[a], v);
        }
        double diag = -dot3(u, gu);
        for (int J = 0; J < 3; ++J) xt[J] = gu[J];
        for (int a = 0; a < 2; ++a)
            for (int J = 0; J < 3; ++J) xn[a][J] = mu * (g1 * Ft[a][J] + gd * vt[a] * m0[J]);
        for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 2; ++b) H[a][b] = mu * (g1 * dot3(Ft[a], Ft[b]) + gd * vt[a] * vt[b]);
        double gt[2] = {0, 0};
        if (model2) {
            const double k = 2 * (r - 1) * mu2 * g;
            for (int a = 0; a < 2; ++a) gt[a] = -2 * (r - 1) * nv * vt[a];
            for (int J = 0; J < 3; ++J) {
                xt[J] -= k * nv * m0[J];
                for (int a = 0; a < 2; ++a) xn[a][J] -= k * vt[a] * m0[J];
            }
            for (int a = 0; a < 2; ++a)
                for (int b = 0; b < 2; ++b) H[a][b] += mu2 * gt[a] * gt[b] - k * vt[a] * vt[b];
            diag += k * nv * nv;
        }
        H[0][0] += diag;
        H[1][1] += diag;
        for (int a = 0; a < 2; ++a)
            for (int i = 0; i < 3; ++i)
                for (int J = 0; J < 3; ++J)
                    B[a][3 * i + J] = t[a][i] * xt[J] + m[i] * xn[a][J]
                                      + (model2 ? mu2 * gt[a] * xF[i] * m0[J] : 0.0);
        relaxation_rows(H[0][0], H[0][1], H[1][1], B[0], B[1], floor, Z[0], Z[1]);
        rank_one(C, Z[0], -inv);
        rank_one(C, Z[1], -inv);
    }
    *W = 0.5 * mu * (FF + inv * wsum) + (model2 ? 0.5 * mu2 * inv * g2sum : 0.0);
    if (!tangent) return;
    for (int p = 1; p < 9; ++p) /* the rank-one sum is symmetric: mirror its upper triangle */
        for (int q = 0; q < p; ++q) C[9 * p + q] = C[9 * q + p];
    for (int p = 0; p < 3; ++p)
        for (int J = 0; J < 3; ++J)
            for (int L = 0; L < 3; ++L) {
                C[9 * (3 * p + J) + 3 * p + L] += S[3 * J + L] + mu * (J == L); /* delta (x) S */
                C[9 * (3 * J + p) + 3 * L + p] += Nm[3 * J + L];                /* N (x) delta */
            }
}

double det3(const double *F) {
    return F[0] * (F[4] * F[8] - F[5] * F[7]) - F[1] * (F[3] * F[8] - F[5] * F[6])
           + F[2] * (F[3] * F[7] - F[4] * F[6]);
}

/* F^-T (row-major) given det F. */
void inv_transpose(const double *F, double J, double *FiT) {
    FiT[0] = (F[4] * F[8] - F[5] * F[7]) / J;
    FiT[1] = (F[5] * F[6] - F[3] * F[8]) / J;
    FiT[2] = (F[3] * F[7] - F[4] * F[6]) / J;
    FiT[3] = (F[2] * F[7] - F[1] * F[8]) / J;
    FiT[4] = (F[0] * F[8] - F[2] * F[6]) / J;
    FiT[5] = (F[1] * F[6] - F[0] * F[7]) / J;
    FiT[6] = (F[1] * F[5] - F[2] * F[4]) / J;
    FiT[7] = (F[2] * F[3] - F[0] * F[5]) / J;
    FiT[8] = (F[0] * F[4] - F[1] * F[3]) / J;
}

/* material._pullback: from Fb = J^(-1/3) F to F, in place on P (9) and C (81). */
static void pullback(const double *F, double J, double *P, double *C, int tangent) {
    double FiT[9], A[9], Pb[9];
    inv_transpose(F, J, FiT);
    const double j3 = pow(J, -1.0 / 3.0), j2 = j3 * j3;
    double PbF = 0;
    for (int p = 0; p < 9; ++p) PbF += P[p] * F[p];
    for (int p = 0; p < 9; ++p) {
        Pb[p] = P[p];
        A[p] = P[p] - PbF / 3 * FiT[p];
        P[p] = j3 * A[p];
    }
    if (!tangent) return;
    double a[9], b[9], s = 0, x[9], y[9];
    for (int p = 0; p < 9; ++p) {
        a[p] = b[p] = 0;
        for (int q = 0; q < 9; ++q) {
            a[p] += C[9 * p + q] * F[q];
            b[p] += F[q] * C[9 * q + p];
        }
    }
    for (int p = 0; p < 9; ++p) s += a[p] * F[p];
    for (int p = 0; p < 9; ++p) {
        x[p] = -(j2 / 3) * a[p] + (j2 * s / 9) * FiT[p] - (j3 / 3) * A[p];
        y[p] = -(j2 / 3) * b[p] - (j3 / 3) * Pb[p];
    }
    const double coef = j3 * PbF / 3;
    for (int i = 0; i < 3; ++i)
        for (int Jj = 0; Jj < 3; ++Jj)
            for (int k = 0; k < 3; ++k)
                for (int L = 0; L < 3; ++L) {
                    const int p = 3 * i + Jj, q = 3 * k + L;
                    C[9 * p + q] = j2 * C[9 * p + q] + x[p] * FiT[q] + FiT[p] * y[q]
                                   + coef * FiT[3 * i + L] * FiT[3 * k + Jj];
                }
}

/* Helix-averaged energy, stress and tangent of N points (see the header). With `rows`
 * (may be NULL) point k's stress and tangent are added to row rows[k] of P and C instead of
 * written to row k. Returns the index of the first point with det F <= 0 (iso only; the points
 * before it are done), or -1. */
long clce_response(long N, int ns, const double *F, const double *n0, const double *n,
                   double mu, double r, double alpha, double mu2, int model2, int tangent,
                   int relax, int iso, const long *rows, double *W, double *P, double *C) {
    for (long k = 0; k < N; ++k) {
        const double *Fk = F + 9 * k;
        double Fb[9], J = 1, Pk[9], Ck[81];
        if (iso) {
            J = det3(Fk);
            if (!(J > 0)) return k;
            const double j3 = pow(J, -1.0 / 3.0);
            for (int p = 0; p < 9; ++p) Fb[p] = j3 * Fk[p];
        } else {
            memcpy(Fb, Fk, sizeof Fb);
        }
        block_point(ns, Fb, n0 + 3 * ns * k, n + 3 * ns * k, mu, r, alpha, mu2, model2,
                    tangent, relax, W + k, Pk, Ck);
        if (iso) pullback(Fk, J, Pk, Ck, tangent);
        const long row = rows ? rows[k] : k;
        double *Po = P + 9 * row, *Co = tangent ? C + 81 * row : 0;
        if (rows) {
            for (int p = 0; p < 9; ++p) Po[p] += Pk[p];
            if (tangent)
                for (int p = 0; p < 81; ++p) Co[p] += Ck[p];
        } else {
            memcpy(Po, Pk, sizeof Pk);
            if (tangent) memcpy(Co, Ck, sizeof Ck);
        }
    }
    return -1;
}

/* The volumetric part of the mixed form at N points: J = det F, cof = J F^-T, the stress
 * S = p cof and, with `tangent`, C = p d2J/dF2 + kappa cof (x) cof, i.e.
 * C_iJkL = p J (FiT_iJ FiT_kL - FiT_iL FiT_kJ) + kappa cof_iJ cof_kL (kappa may be NULL: 0).
 * p (N): the multiplier plus the penalty's kappa (J - 1) (kPa). Written, not added. Returns
 * the index of the first point with det F <= 0 (nothing written from it on), or -1. */
long clce_volumetric(long N, const double *F, const double *p, const double *kappa,
                     int tangent, double *Jout, double *cof, double *S, double *C) {
    for (long k = 0; k < N; ++k) {
        const double *Fk = F + 9 * k;
        const double J = det3(Fk);
        if (!(J > 0)) return k;
        double FiT[9];
        inv_transpose(Fk, J, FiT);
        Jout[k] = J;
        double *ck = cof + 9 * k, *sk = S + 9 * k;
        for (int q = 0; q < 9; ++q) {
            ck[q] = J * FiT[q];
            sk[q] = p[k] * ck[q];
        }
        if (!tangent) continue;
        const double pj = p[k] * J, kap = kappa ? kappa[k] : 0.0;
        double *Ct = C + 81 * k;
        for (int i = 0; i < 3; ++i)
            for (int Jj = 0; Jj < 3; ++Jj)
                for (int m = 0; m < 3; ++m)
                    for (int L = 0; L < 3; ++L)
                        Ct[9 * (3 * i + Jj) + 3 * m + L] =
                            pj * (FiT[3 * i + Jj] * FiT[3 * m + L] - FiT[3 * i + L] * FiT[3 * m + Jj])
                            + kap * ck[3 * i + Jj] * ck[3 * m + L];
    }
    return -1;
}

/* Unit null vector of the symmetric M - lam I (m: M00 M01 M02 M11 M12 M22): the largest cross
 * product of two of its rows (director._null_vector). */
static void null_vector(const double *m, double lam, double *out) {
    const double a0 = m[0] - lam, a1 = m[3] - lam, a2 = m[5] - lam;
    const double m01 = m[1], m02 = m[2], m12 = m[4];
    const double c[3][3] = {
        {m01 * m12 - m02 * a1, m02 * m01 - a0 * m12, a0 * a1 - m01 * m01},
        {m01 * a2 - m02 * m12, m02 * m02 - a0 * a2, a0 * m12 - m01 * m02},
        {a1 * a2 - m12 * m12, m12 * m02 - m01 * a2, m01 * m12 - a1 * m02}};
    int best = 0;
    double sq[3];
    for (int k = 0; k < 3; ++k) {
        sq[k] = dot3(c[k], c[k]);
        if (sq[k] > sq[best]) best = k;
    }
    const double s = 1.0 / sqrt(sq[best] > 1e-300 ? sq[best] : 1e-300);
    for (int i = 0; i < 3; ++i) out[i] = c[best][i] * s;
}

/* Cyclic Jacobi rotations: the eigenvector of the smallest eigenvalue of the symmetric 3x3 M
 * (the fallback where the closed form is ill-conditioned; numpy's eigh in the reference). */
static void jacobi_smallest(const double *m, double *out) {
    double A[3][3] = {{m[0], m[1], m[2]}, {m[1], m[3], m[4]}, {m[2], m[4], m[5]}};
    double V[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int sweep = 0; sweep < 50; ++sweep) {
        const double off = A[0][1] * A[0][1] + A[0][2] * A[0][2] + A[1][2] * A[1][2];
        const double diag = A[0][0] * A[0][0] + A[1][1] * A[1][1] + A[2][2] * A[2][2];
        if (off <= 1e-32 * diag || off == 0.0) break;
        for (int p = 0; p < 2; ++p)
            for (int q = p + 1; q < 3; ++q) {
                if (A[p][q] == 0.0) continue;
                const double th = 0.5 * (A[q][q] - A[p][p]) / A[p][q];
                const double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1));
                const double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 3; ++k) { /* A <- A R, then R^T A */
                    const double akp = A[k][p], akq = A[k][q];
                    A[k][p] = c * akp - s * akq;
                    A[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) {
                    const double apk = A[p][k], aqk = A[q][k];
                    A[p][k] = c * apk - s * aqk;
                    A[q][k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; ++k) {
                    const double vkp = V[k][p], vkq = V[k][q];
                    V[k][p] = c * vkp - s * vkq;
                    V[k][q] = s * vkp + c * vkq;
                }
            }
    }
    int k = 0;
    if (A[1][1] < A[k][k]) k = 1;
    if (A[2][2] < A[k][k]) k = 2;
    for (int i = 0; i < 3; ++i) out[i] = V[i][k];
}

/* Model 1's directors: for every point and sample, the unit eigenvector of the smallest
 * eigenvalue of M = g1 F F^T + gd (F n0)(F n0)^T (F replaced by J^(-1/3) F with `iso`), its sign
 * aligned with ref (N, ns, 3). Closed form (director.smallest_eigenvector) with the Jacobi
 * fallback where the two smallest eigenvalues are closer than rtol times the spectral radius.
 * Returns the number of points that took the fallback. */
long clce_directors1(long N, int ns, const double *F, const double *n0, const double *ref,
                     double g1, double gd, double rtol, int iso, double *out) {
    long fallbacks = 0;
    for (long k = 0; k < N; ++k) {
        const double *Fk = F + 9 * k;
        const double sc = iso ? pow(det3(Fk), -2.0 / 3.0) : 1.0; /* J^(-2/3): M is quadratic */
        double B[6]; /* g1 F F^T */
        B[0] = g1 * sc * dot3(Fk, Fk);
        B[1] = g1 * sc * dot3(Fk, Fk + 3);
        B[2] = g1 * sc * dot3(Fk, Fk + 6);
        B[3] = g1 * sc * dot3(Fk + 3, Fk + 3);
        B[4] = g1 * sc * dot3(Fk + 3, Fk + 6);
        B[5] = g1 * sc * dot3(Fk + 6, Fk + 6);
        for (int s = 0; s < ns; ++s) {
            const double *m0 = n0 + 3 * (ns * k + s), *rf = ref + 3 * (ns * k + s);
            double *o = out + 3 * (ns * k + s);
            double v[3];
            for (int i = 0; i < 3; ++i) v[i] = dot3(Fk + 3 * i, m0);
            const double w = gd * sc;
            const double m[6] = {B[0] + w * v[0] * v[0], B[1] + w * v[0] * v[1],
                                 B[2] + w * v[0] * v[2], B[3] + w * v[1] * v[1],
                                 B[4] + w * v[1] * v[2], B[5] + w * v[2] * v[2]};
            const double q = (m[0] + m[3] + m[5]) / 3;
            const double d0 = m[0] - q, d1 = m[3] - q, d2 = m[5] - q;
            const double p = sqrt((d0 * d0 + d1 * d1 + d2 * d2
                                   + 2 * (m[1] * m[1] + m[2] * m[2] + m[4] * m[4])) / 6);
            const double det = d0 * (d1 * d2 - m[4] * m[4]) - m[1] * (m[1] * d2 - m[4] * m[2])
                               + m[2] * (m[1] * m[4] - d1 * m[2]);
            int bad = !(p > 0);
            double lam_min = q;
            if (!bad) {
                double x = det / (2 * p * p * p);
                x = x < -1 ? -1 : (x > 1 ? 1 : x);
                const double phi = acos(x) / 3;
                const double lam_max = q + 2 * p * cos(phi);
                lam_min = q + 2 * p * cos(phi + 2 * M_PI / 3);
                const double gap = 3 * q - lam_max - 2 * lam_min;
                const double scale = fabs(lam_min) > fabs(lam_max) ? fabs(lam_min) : fabs(lam_max);
                bad = !(gap > rtol * scale);
            }
            if (bad) {
                jacobi_smallest(m, o);
                ++fallbacks;
            } else {
                double e[3];
                null_vector(m, lam_min, e);
                const double rq = m[0] * e[0] * e[0] + m[3] * e[1] * e[1] + m[5] * e[2] * e[2]
                                  + 2 * (m[1] * e[0] * e[1] + m[2] * e[0] * e[2]
                                         + m[4] * e[1] * e[2]);
                null_vector(m, rq, o);
            }
            if (dot3(o, rf) < 0)
                for (int i = 0; i < 3; ++i) o[i] = -o[i];
        }
    }
    return fallbacks;
}

/* Smallest isochoric rank-one curvature q = a.Q(N)a over unit a with a.F^-T N = 0, for one
 * normal (ellipticity.projected_curvature): Q_ik = C_iJkL N_J N_L projected on the plane.
 * A (9 x 6) holds C_iJkL symmetrised in (J, L), so that Q_ik = sum_s A[ik][s] (N N)_s. */
#define R2 0.70710678118654752440
static const double COMPASS[8][2] = {{1, 0}, {R2, R2}, {0, 1}, {-R2, R2},
                                     {-1, 0}, {-R2, -R2}, {0, -1}, {R2, -R2}};
static const int SYM_J[6] = {0, 1, 2, 0, 0, 1}, SYM_L[6] = {0, 1, 2, 1, 2, 2};

void symmetrised(const double *C, double *A) {
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k)
            for (int s = 0; s < 6; ++s) {
                const int J = SYM_J[s], L = SYM_L[s];
                const double c = C[9 * (3 * i + J) + 3 * k + L];
                A[6 * (3 * i + k) + s] = J == L ? c : c + C[9 * (3 * i + L) + 3 * k + J];
            }
}

double projected_curvature(const double *Fi, const double *A, const double *N,
                                  double *a) {
    double Q[9], m[3], t1[3], t2[3];
    const double nn[6] = {N[0] * N[0], N[1] * N[1], N[2] * N[2],
                          N[0] * N[1], N[0] * N[2], N[1] * N[2]};
    for (int p = 0; p < 9; ++p) {
        const double *row = A + 6 * p;
        Q[p] = row[0] * nn[0] + row[1] * nn[1] + row[2] * nn[2] + row[3] * nn[3]
               + row[4] * nn[4] + row[5] * nn[5];
    }
    for (int i = 0; i < 3; ++i) m[i] = Fi[i] * N[0] + Fi[3 + i] * N[1] + Fi[6 + i] * N[2];
    const double nm = sqrt(dot3(m, m));
    for (int i = 0; i < 3; ++i) m[i] /= nm;
    tangent_basis(m, t1, t2);
    double Q1[3], Q2[3];
    for (int i = 0; i < 3; ++i) {
        Q1[i] = Q[3 * i] * t1[0] + Q[3 * i + 1] * t1[1] + Q[3 * i + 2] * t1[2];
        Q2[i] = Q[3 * i] * t2[0] + Q[3 * i + 1] * t2[1] + Q[3 * i + 2] * t2[2];
    }
    const double q00 = dot3(t1, Q1), q11 = dot3(t2, Q2);
    const double q01 = 0.5 * (dot3(t2, Q1) + dot3(t1, Q2));
    const double q = 0.5 * (q00 + q11) - hypot(0.5 * (q00 - q11), q01);
    const double phi = 0.5 * atan2(-2 * q01, -(q00 - q11));
    for (int i = 0; i < 3; ++i) a[i] = cos(phi) * t1[i] + sin(phi) * t2[i];
    return q;
}

/* The minimum of projected_curvature over unit N per point (ellipticity.acoustic_minimum):
 * the fixed set dirs (ndir, 3), the optional start (N, 3), then `refine` halvings of a
 * pattern search from the angle h; a candidate above `screen` halved at every halving is
 * left (it cannot reach 0). Returns the index of a singular F, or -1. */
long clce_acoustic(long N, const double *F, const double *C, int ndir, const double *dirs,
                   const double *start, int refine, double h0, double screen, double *q,
                   double *Nout, double *aout) {
    for (long p = 0; p < N; ++p) {
        const double *Fp = F + 9 * p;
        const double J = det3(Fp);
        if (!(fabs(J) > 0)) return p;
        double FiT[9], Fi[9], best[3], a[3], besta[3], Cp[54];
        symmetrised(C + 81 * p, Cp);
        inv_transpose(Fp, J, FiT);
        for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) Fi[3 * i + k] = FiT[3 * k + i];
        /* the three lowest of the fixed set (and the start), each refined */
        double tq[3] = {INFINITY, INFINITY, INFINITY}, tn[3][3];
        for (int d = 0; d <= ndir; ++d) {
            const double *n = d < ndir ? dirs + 3 * d : (start ? start + 3 * p : NULL);
            if (!n) break;
            double qd = projected_curvature(Fi, Cp, n, a);
            double nd[3] = {n[0], n[1], n[2]};
            for (int k = 0; k < 3; ++k)
                if (qd < tq[k]) {  /* insert, shifting the rest down */
                    for (int j = 2; j > k; --j) {
                        tq[j] = tq[j - 1];
                        memcpy(tn[j], tn[j - 1], sizeof tn[j]);
                    }
                    tq[k] = qd;
                    memcpy(tn[k], nd, sizeof nd);
                    break;
                }
        }
        double bq = INFINITY;
        if (tq[0] > screen) {  /* far from losing ellipticity: the fixed set's value will do */
            bq = tq[0];
            memcpy(best, tn[0], sizeof best);
            projected_curvature(Fi, Cp, best, besta);
        }
        for (int c0 = 0; c0 < 3 && tq[0] <= screen; ++c0) {
            if (!(tq[c0] < INFINITY)) continue;
            double cq = tq[c0], cn[3], ca[3];
            memcpy(cn, tn[c0], sizeof cn);
            projected_curvature(Fi, Cp, cn, ca);
            double h = h0, bound = screen;
            for (int it = 0; it < refine && cq <= bound; ++it, h *= 0.5, bound *= 0.5) {
                for (int move = 0; move < 3; ++move) {  /* move while a neighbour is lower */
                    double t1[3], t2[3], cand[3], c = cos(h), s = sin(h), nb[3];
                    tangent_basis(cn, t1, t2);
                    memcpy(nb, cn, sizeof nb);
                    int moved = 0;
                    for (int k = 0; k < 8; ++k) {  /* the diagonals too: q has kinks */
                        for (int i = 0; i < 3; ++i)
                            cand[i] = c * nb[i] + s * (COMPASS[k][0] * t1[i]
                                                       + COMPASS[k][1] * t2[i]);
                        const double qd = projected_curvature(Fi, Cp, cand, a);
                        if (qd < cq) {
                            cq = qd;
                            memcpy(cn, cand, sizeof cn);
                            memcpy(ca, a, sizeof ca);
                            moved = 1;
                        }
                    }
                    if (!moved) break;
                }
            }
            if (cq < bq) {
                bq = cq;
                memcpy(best, cn, sizeof best);
                memcpy(besta, ca, sizeof besta);
            }
        }
        q[p] = bq;
        memcpy(Nout + 3 * p, best, sizeof best);
        memcpy(aout + 3 * p, besta, sizeof besta);
    }
    return -1;
}
