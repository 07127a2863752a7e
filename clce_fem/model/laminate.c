/* The relaxed energy's local solver, compiled: first-order laminates at N points.
 *
 * A translation of the NumPy reference clce_fem/model/laminate_newton.py (`_search`,
 * `_newton`, `_stress_tangent`), whose maths and notation it follows: the unknowns of a point
 * are z = (lam, a, phi), phi a chart of the layers' normal N re-centred at every iteration,
 * with the volume constraint g = a . F^-T N = 0; the phases F+ = F + (1 - lam) a N^T and
 * F- = F - lam a N^T take model 1's minimising directors and the helix-averaged energy of
 * kernel.c. Per point:
 *
 *   F     (9)       isochoric deformation gradient, row-major
 *   n0    (ns, 3)   programmed directors; ref (ns, 3) their sign references
 *   Wb    (1), Cb (81)   the pointwise energy and tangent at F (the onset test's)
 *   fresh            search a new laminate from (qN, qa), the acoustic tensor's softest pair,
 *                    and from the fixed normals dirs (ndir, 3)
 *   lam, a (3), N (3)  in: the start (ignored where fresh); out: the converged laminate
 *   keep             out: the laminate lowers the energy (else W, P, C are not written)
 *   W, P (9), C (81) out: the relaxed energy, stress and consistent tangent (kPa)
 *
 * Loaded by clce_fem/model/ckernel.py with ctypes; C99, libm only. Units: moduli kPa. */
#include <math.h>
#include <string.h>

#include "kernel.h"

typedef struct {
    int ns;
    const double *n0, *ref;
    double mu, r, alpha, g1, gd;
} Elastomer;

typedef struct {
    double lam, a[3], N[3], D[9], W[2], P[2][9], C[2][81], f;
} Phases;

/* What the stress and tangent reuse of the derivatives (laminate_newton._derivatives' extra). */
typedef struct {
    double l1, dP[9], Pbar[9], Cbar[81], dC[81], Cd[9], J[9][5], t[2][3], m[3], c[3], g;
} Parts;

/* One phase: model 1's directors at F, then the energy (and stress, tangent). */
static void phase_energy(const Elastomer *e, const double *F, int tangent, double *W,
                         double *P, double *C) {
    double n[3 * e->ns];
    clce_directors1(1, e->ns, F, e->n0, e->ref, e->g1, e->gd, 1e-3, 0, n);
    block_point(e->ns, F, e->n0, n, e->mu, e->r, e->alpha, 0.0, 0, tangent, 1, W, P, C);
}

static void evaluate(const Elastomer *e, const double *F, double lam, const double *a,
                     const double *N, int tangent, Phases *ph) {
    double Fp[9], Fm[9];
    ph->lam = lam;
    memcpy(ph->a, a, sizeof ph->a);
    memcpy(ph->N, N, sizeof ph->N);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const int p = 3 * i + j;
            ph->D[p] = a[i] * N[j];
            Fp[p] = F[p] + (1 - lam) * ph->D[p];
            Fm[p] = F[p] - lam * ph->D[p];
        }
    phase_energy(e, Fp, tangent, ph->W, ph->P[0], ph->C[0]);
    phase_energy(e, Fm, tangent, ph->W + 1, ph->P[1], ph->C[1]);
    ph->f = lam * ph->W[0] + (1 - lam) * ph->W[1];
}

/* (F^-T v)_i = sum_j Fi[j][i] v_j and (F^-1 v)_i (Fi = F^-1, row-major). */
static void inv_t_times(const double *Fi, const double *v, double *out) {
    for (int i = 0; i < 3; ++i) out[i] = Fi[i] * v[0] + Fi[3 + i] * v[1] + Fi[6 + i] * v[2];
}

static void inv_times(const double *Fi, const double *v, double *out) {
    for (int i = 0; i < 3; ++i) out[i] = dot3(Fi + 3 * i, v);
}

/* Gradient of the Lagrangian, Hessian, constraint gradient gz and multiplier beta. */
static void derivatives(const double *Fi, const Phases *ph, double *grad, double *H,
                        double *gz, double *beta, Parts *x) {
    const double lam = ph->lam, l1 = lam * (1 - lam);
    const double *a = ph->a, *N = ph->N, *d = ph->D;
    double Chat[81], fD[9], flamD[9], dCd[9], CJ[9][5];
    x->l1 = l1;
    for (int p = 0; p < 9; ++p) {
        x->dP[p] = ph->P[0][p] - ph->P[1][p];
        x->Pbar[p] = lam * ph->P[0][p] + (1 - lam) * ph->P[1][p];
        fD[p] = l1 * x->dP[p];
    }
    for (int p = 0; p < 81; ++p) {
        x->Cbar[p] = lam * ph->C[0][p] + (1 - lam) * ph->C[1][p];
        Chat[p] = (1 - lam) * ph->C[0][p] + lam * ph->C[1][p];
        x->dC[p] = ph->C[0][p] - ph->C[1][p];
    }
    tangent_basis(N, x->t[0], x->t[1]);
    memset(x->J, 0, sizeof x->J); /* dD / d(a, phi) */
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            x->J[3 * i + j][i] = N[j];
            x->J[3 * i + j][3] = a[i] * x->t[0][j];
            x->J[3 * i + j][4] = a[i] * x->t[1][j];
        }
    double flam = ph->W[0] - ph->W[1], dPD = 0, dCdd = 0;
    for (int p = 0; p < 9; ++p) {
        flam -= x->Pbar[p] * d[p];
        dPD += x->dP[p] * d[p];
        x->Cd[p] = dCd[p] = 0;
        for (int q = 0; q < 9; ++q) {
            x->Cd[p] += x->Cbar[9 * p + q] * d[q];
            dCd[p] += x->dC[9 * p + q] * d[q];
        }
        dCdd += d[p] * x->Cd[p];
        flamD[p] = (1 - 2 * lam) * x->dP[p] - l1 * dCd[p];
    }
    memset(H, 0, 36 * sizeof(double));
    grad[0] = flam;
    H[0] = -2 * dPD + dCdd;
    for (int w = 0; w < 5; ++w) {
        double gw = 0, hw = 0;
        for (int p = 0; p < 9; ++p) {
            gw += x->J[p][w] * fD[p];
            hw += x->J[p][w] * flamD[p];
            CJ[p][w] = 0;
            for (int q = 0; q < 9; ++q) CJ[p][w] += Chat[9 * p + q] * x->J[q][w];
        }
        grad[1 + w] = gw;
        H[1 + w] = H[6 * (1 + w)] = hw;
    }
    for (int v = 0; v < 5; ++v)
        for (int w = 0; w < 5; ++w) {
            double h = 0;
            for (int p = 0; p < 9; ++p) h += x->J[p][v] * CJ[p][w];
            H[6 * (1 + v) + 1 + w] = l1 * h;
        }
    double aDN = 0;
    for (int i = 0; i < 3; ++i) {
        for (int s = 0; s < 2; ++s) {
            const double fDt = dot3(fD + 3 * i, x->t[s]); /* f_D[i, :] . t_s */
            H[6 * (1 + i) + 4 + s] += fDt;
            H[6 * (4 + s) + 1 + i] += fDt;
        }
        aDN += a[i] * dot3(fD + 3 * i, N);
    }
    H[6 * 4 + 4] -= aDN;
    H[6 * 5 + 5] -= aDN;
    inv_t_times(Fi, N, x->m);
    inv_times(Fi, a, x->c);
    x->g = dot3(a, x->m);
    gz[0] = 0;
    for (int i = 0; i < 3; ++i) gz[1 + i] = x->m[i];
    gz[4] = dot3(x->c, x->t[0]);
    gz[5] = dot3(x->c, x->t[1]);
    double gg = 0, gf = 0;
    for (int w = 0; w < 6; ++w) {
        gg += gz[w] * gz[w];
        gf += gz[w] * grad[w];
    }
    const double b = -gf / gg;
    for (int s = 0; s < 2; ++s) { /* the constraint's Hessian: (F^-T t_s)_i and -g */
        double FiTt[3];
        inv_t_times(Fi, x->t[s], FiTt);
        for (int i = 0; i < 3; ++i) {
            H[6 * (1 + i) + 4 + s] += b * FiTt[i];
            H[6 * (4 + s) + 1 + i] += b * FiTt[i];
        }
        H[6 * (4 + s) + 4 + s] -= b * x->g;
    }
    for (int w = 0; w < 6; ++w) grad[w] += b * gz[w];
    *beta = b;
}

/* Orthonormal basis Z (6 x 5, row-major) of the plane orthogonal to gz: the columns but one
 * of the Householder reflection mapping gz to a coordinate axis. */
static void null_space(const double *gz, double *Z) {
    double v[6], w[6], nv = 0, ww = 0;
    for (int i = 0; i < 6; ++i) nv += gz[i] * gz[i];
    nv = sqrt(nv);
    int axis = 0;
    for (int i = 0; i < 6; ++i) {
        v[i] = w[i] = gz[i] / nv;
        if (fabs(v[i]) > fabs(v[axis])) axis = i;
    }
    w[axis] -= v[axis] > 0 ? 1.0 : -1.0;
    for (int i = 0; i < 6; ++i) ww += w[i] * w[i];
    for (int i = 0; i < 6; ++i)
        for (int j = 0, col = 0; j < 6; ++j) {
            if (j == axis) continue;
            Z[5 * i + col++] = (i == j) - 2 * w[i] * w[j] / ww;
        }
}

/* Eigenvalues ev and eigenvectors (columns of V) of the symmetric n x n A (destroyed), by
 * cyclic Jacobi rotations. */
static void jacobi_eigen(int n, double *A, double *ev, double *V) {
    for (int i = 0; i < n * n; ++i) V[i] = (i % (n + 1)) == 0;
    for (int sweep = 0; sweep < 60; ++sweep) {
        double off = 0, diag = 0;
        for (int p = 0; p < n; ++p) {
            diag += A[n * p + p] * A[n * p + p];
            for (int q = p + 1; q < n; ++q) off += A[n * p + q] * A[n * p + q];
        }
        if (!(off > 1e-30 * diag)) break;
        for (int p = 0; p < n; ++p)
            for (int q = p + 1; q < n; ++q) {
                const double apq = A[n * p + q];
                if (apq == 0.0) continue;
                const double th = (A[n * q + q] - A[n * p + p]) / (2 * apq);
                const double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1));
                const double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < n; ++k) { /* columns, then rows: A <- R^T A R */
                    const double kp = A[n * k + p], kq = A[n * k + q];
                    A[n * k + p] = c * kp - s * kq;
                    A[n * k + q] = s * kp + c * kq;
                }
                for (int k = 0; k < n; ++k) {
                    const double pk = A[n * p + k], qk = A[n * q + k];
                    A[n * p + k] = c * pk - s * qk;
                    A[n * q + k] = s * pk + c * qk;
                }
                for (int k = 0; k < n; ++k) {
                    const double vp = V[n * k + p], vq = V[n * k + q];
                    V[n * k + p] = c * vp - s * vq;
                    V[n * k + q] = s * vp + c * vq;
                }
            }
    }
    for (int i = 0; i < n; ++i) ev[i] = A[n * i + i];
}

/* The trial laminate z + scale dz, with the constraint a . F^-T N = 0 restored. */
static void step(const double *Fi, const Phases *ph, const double *dz, double scale,
                 double *lam, double *a, double *N) {
    double t1[3], t2[3], m[3];
    tangent_basis(ph->N, t1, t2);
    const double l = ph->lam + scale * dz[0];
    *lam = l < 1e-6 ? 1e-6 : (l > 1 - 1e-6 ? 1 - 1e-6 : l);
    for (int i = 0; i < 3; ++i) {
        a[i] = ph->a[i] + scale * dz[1 + i];
        N[i] = ph->N[i] + scale * (dz[4] * t1[i] + dz[5] * t2[i]);
    }
    const double nN = sqrt(dot3(N, N));
    for (int i = 0; i < 3; ++i) N[i] /= nN;
    inv_t_times(Fi, N, m);
    const double k = dot3(a, m) / dot3(m, m);
    for (int i = 0; i < 3; ++i) a[i] -= k * m[i];
}

/* Newton in the constraint's null space from ph (updated in place): its iterations. */
static int newton(const Elastomer *e, const double *F, const double *Fi, Phases *ph,
                  int max_its, double tol) {
    const double mu = e->mu;
    for (int it = 0; it < max_its; ++it) {
        double grad[6], H[36], gz[6], beta, Z[30], gr[5], Hr[25], ev[5], V[25], dr[5], dz[6];
        Parts x;
        derivatives(Fi, ph, grad, H, gz, &beta, &x);
        null_space(gz, Z);
        double gn = 0;
        for (int v = 0; v < 5; ++v) {
            gr[v] = 0;
            for (int w = 0; w < 6; ++w) gr[v] += Z[5 * w + v] * grad[w];
            gn += gr[v] * gr[v];
        }
        if (sqrt(gn) <= tol * mu) return it;
        for (int u = 0; u < 5; ++u)
            for (int v = 0; v < 5; ++v) {
                double h = 0;
                for (int w = 0; w < 6; ++w)
                    for (int y = 0; y < 6; ++y) h += Z[5 * w + u] * H[6 * w + y] * Z[5 * y + v];
                Hr[5 * u + v] = h;
            }
        jacobi_eigen(5, Hr, ev, V);
        double emax = 0;
        for (int k = 0; k < 5; ++k) emax = fmax(emax, fabs(ev[k]));
        const double floor = 1e-6 * fmax(emax, mu * 1e-6);
        for (int k = 0; k < 5; ++k) ev[k] = fmax(fabs(ev[k]), floor); /* a descent direction */
        for (int v = 0; v < 5; ++v) {
            dr[v] = 0;
            for (int k = 0; k < 5; ++k) {
                double vg = 0;
                for (int u = 0; u < 5; ++u) vg += V[5 * u + k] * gr[u];
                dr[v] -= V[5 * v + k] * vg / ev[k];
            }
        }
        double slope = 0, na = 0;
        for (int v = 0; v < 5; ++v) slope += gr[v] * dr[v];
        for (int w = 0; w < 6; ++w) {
            dz[w] = 0;
            for (int v = 0; v < 5; ++v) dz[w] += Z[5 * w + v] * dr[v];
            if (w) na += dz[w] * dz[w];
        }
        const double big = fmax(fabs(dz[0]) / 0.25, sqrt(na) / 0.5);
        double scale = 1 / fmax(big, 1.0);
        const double f0 = ph->f;
        int accepted = 0;
        for (int h = 0; h < 12 && !accepted; ++h, scale *= 0.5) { /* backtracking (Armijo) */
            double lam, a[3], N[3];
            Phases trial;
            step(Fi, ph, dz, scale, &lam, a, N);
            evaluate(e, F, lam, a, N, 1, &trial);
            if (trial.f <= f0 + 1e-4 * scale * slope + 1e-14 * mu) {
                *ph = trial;
                accepted = 1;
            }
        }
        if (!accepted) return it + 1; /* no decrease along the step: at the round-off floor */
    }
    return max_its;
}

/* X = K^-1 B for the 7 x 7 K and 7 x 9 B (both destroyed), Gaussian elimination with
 * partial pivoting. */
static void solve7(double *K, double *B, double *X) {
    for (int c = 0; c < 7; ++c) {
        int piv = c;
        for (int r = c + 1; r < 7; ++r)
            if (fabs(K[7 * r + c]) > fabs(K[7 * piv + c])) piv = r;
        if (piv != c) {
            for (int k = 0; k < 7; ++k) {
                const double tk = K[7 * c + k];
                K[7 * c + k] = K[7 * piv + k];
                K[7 * piv + k] = tk;
            }
            for (int k = 0; k < 9; ++k) {
                const double tk = B[9 * c + k];
                B[9 * c + k] = B[9 * piv + k];
                B[9 * piv + k] = tk;
            }
        }
        for (int r = c + 1; r < 7; ++r) {
            const double f = K[7 * r + c] / K[7 * c + c];
            for (int k = c; k < 7; ++k) K[7 * r + k] -= f * K[7 * c + k];
            for (int k = 0; k < 9; ++k) B[9 * r + k] -= f * B[9 * c + k];
        }
    }
    for (int r = 6; r >= 0; --r)
        for (int k = 0; k < 9; ++k) {
            double s = B[9 * r + k];
            for (int j = r + 1; j < 7; ++j) s -= K[7 * r + j] * X[9 * j + k];
            X[9 * r + k] = s / K[7 * r + r];
        }
}

/* The relaxed stress dL/dF and, with `tangent`, d2L/dF2 - B^T K^-1 B. */
static void stress_tangent(const double *Fi, const Phases *ph, int tangent, double mu,
                           double shift, double *P, double *C) {
    double grad[6], H[36], gz[6], beta, gF[9];
    Parts x;
    derivatives(Fi, ph, grad, H, gz, &beta, &x);
    const double *m = x.m, *c = x.c;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            gF[3 * i + j] = -m[i] * c[j];
            P[3 * i + j] = x.Pbar[3 * i + j] + beta * gF[3 * i + j];
        }
    if (!tangent) return;
    double B[63], K[49], X[63], FiTt[2][3];
    for (int p = 0; p < 9; ++p) {
        B[p] = x.dP[p] - x.Cd[p];
        B[54 + p] = gF[p];
        for (int w = 0; w < 5; ++w) {
            double s = 0;
            for (int q = 0; q < 9; ++q) s += x.dC[9 * p + q] * x.J[q][w];
            B[9 * (1 + w) + p] = x.l1 * s;
        }
    }
    for (int s = 0; s < 2; ++s) inv_t_times(Fi, x.t[s], FiTt[s]);
    for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) {
            for (int i = 0; i < 3; ++i) /* the multiplier's term: -m (x) F^-1 e_i */
                B[9 * (1 + i) + 3 * k + l] -= beta * m[k] * Fi[3 * l + i];
            for (int s = 0; s < 2; ++s) /* and -(F^-T t_s) (x) F^-1 a */
                B[9 * (4 + s) + 3 * k + l] -= beta * FiTt[s][k] * c[l];
        }
    for (int u = 0; u < 7; ++u)
        for (int v = 0; v < 7; ++v)
            K[7 * u + v] = u < 6 && v < 6 ? H[6 * u + v] + (u == v) * shift * mu
                           : (u == 6 && v == 6 ? 0.0 : gz[u < 6 ? u : v]);
    double Bc[63];
    memcpy(Bc, B, sizeof Bc);
    solve7(K, Bc, X);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k)
                for (int l = 0; l < 3; ++l) {
                    const int p = 3 * i + j, q = 3 * k + l;
                    double v = x.Cbar[9 * p + q]
                               + beta * (Fi[3 * l + i] * m[k] * c[j] + m[i] * Fi[3 * j + k] * c[l]);
                    for (int r = 0; r < 7; ++r) v -= B[9 * r + p] * X[9 * r + q];
                    C[9 * p + q] = v;
                }
}

/* A new laminate: the best of Newton from the `starts` lowest of (normal, softest a) pairs,
 * each at its best amplitude and fraction. */
static void search(const Elastomer *e, const double *F, const double *Fi, const double *Cb,
                   const double *qN, const double *qa, int ndir, const double *dirs,
                   int namp, const double *amps, int nfrac, const double *fracs, int starts,
                   int its, double tol, Phases *out) {
    const int nd = ndir + 1;
    double A[54], nrm[nd][3], ad[nd][3], best[nd], amp[nd], frac[nd];
    symmetrised(Cb, A);
    for (int d = 0; d < nd; ++d) {
        memcpy(nrm[d], d ? dirs + 3 * (d - 1) : qN, sizeof nrm[d]);
        projected_curvature(Fi, A, nrm[d], ad[d]);
        best[d] = INFINITY;
        amp[d] = 0;
        frac[d] = 0.5;
    }
    memcpy(ad[0], qa, sizeof ad[0]);
    Phases ph;
    for (int fi = 0; fi < nfrac; ++fi)
        for (int s = 0; s < namp; ++s)
            for (int d = 0; d < nd; ++d) {
                const double a[3] = {amps[s] * ad[d][0], amps[s] * ad[d][1], amps[s] * ad[d][2]};
                evaluate(e, F, fracs[fi], a, nrm[d], 0, &ph);
                if (ph.f < best[d]) {
                    best[d] = ph.f;
                    amp[d] = amps[s];
                    frac[d] = fracs[fi];
                }
            }
    out->f = INFINITY;
    for (int k = 0; k < starts && k < nd; ++k) {
        int d = -1; /* the k-th lowest: take the lowest left and mark it taken */
        for (int j = 0; j < nd; ++j)
            if (best[j] < INFINITY && (d < 0 || best[j] < best[d])) d = j;
        if (d < 0) break;
        best[d] = INFINITY;
        const double a[3] = {amp[d] * ad[d][0], amp[d] * ad[d][1], amp[d] * ad[d][2]};
        evaluate(e, F, frac[d], a, nrm[d], 1, &ph);
        newton(e, F, Fi, &ph, its, tol);
        if (ph.f < out->f) *out = ph;
    }
}

long clce_laminate(long n, int ns, const double *F, const double *n0, const double *ref,
                   double mu, double r, double alpha, const double *Wb, const double *Cb,
                   const int *fresh, const double *qN, const double *qa, int ndir,
                   const double *dirs, int namp, const double *amps, int nfrac,
                   const double *fracs, int starts, int search_its, int max_its, double tol,
                   double shift, int tangent, double *lam, double *a, double *N, int *keep,
                   double *W, double *P, double *C) {
    const double c = 1 - 1 / r;
    Elastomer e = {ns, 0, 0, mu, r, alpha, alpha - c, -alpha - c * (r - 1)};
    long most = 0;
    for (long k = 0; k < n; ++k) {
        const double *Fk = F + 9 * k;
        double FiT[9], Fi[9], m[3];
        const double J = det3(Fk);
        if (!(J > 0)) return -(k + 1);
        inv_transpose(Fk, J, FiT);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) Fi[3 * i + j] = FiT[3 * j + i];
        e.n0 = n0 + 3 * ns * k;
        e.ref = ref + 3 * ns * k;
        double l = lam[k], *ak = a + 3 * k, *Nk = N + 3 * k;
        Phases ph;
        if (fresh[k]) {
            search(&e, Fk, Fi, Cb + 81 * k, qN + 3 * k, qa + 3 * k, ndir, dirs, namp, amps,
                   nfrac, fracs, starts, search_its, tol, &ph);
            l = ph.lam;
            memcpy(ak, ph.a, 3 * sizeof(double));
            memcpy(Nk, ph.N, 3 * sizeof(double));
        }
        inv_t_times(Fi, Nk, m);
        const double s = dot3(ak, m) / dot3(m, m);
        for (int i = 0; i < 3; ++i) ak[i] -= s * m[i];
        evaluate(&e, Fk, l, ak, Nk, 1, &ph);
        const int its = newton(&e, Fk, Fi, &ph, max_its, tol);
        most = its > most ? its : most;
        lam[k] = ph.lam;
        memcpy(ak, ph.a, 3 * sizeof(double));
        memcpy(Nk, ph.N, 3 * sizeof(double));
        keep[k] = ph.f < Wb[k] - 1e-12 * mu && ph.lam > 1e-5 && ph.lam < 1 - 1e-5
                  && sqrt(dot3(ph.a, ph.a)) > 1e-8;
        if (!keep[k]) continue;
        W[k] = ph.f;
        stress_tangent(Fi, &ph, tangent, mu, shift, P + 9 * k, C + 81 * k);
    }
    return most;
}
