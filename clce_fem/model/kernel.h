/* The helpers kernel.c shares with laminate.c (internal to the compiled library; the notation
 * is that of kernel.c's header). */
#ifndef CLCE_KERNEL_H
#define CLCE_KERNEL_H

double dot3(const double *a, const double *b);
/* Orthonormal t1, t2 tangent to the unit sphere at n, t2 = n x t1. */
void tangent_basis(const double *n, double *t1, double *t2);
/* W, P (9) and, with `tangent`, C (81) of the helix-averaged energy at F, directors n. */
void block_point(int ns, const double *F, const double *n0, const double *n, double mu,
                 double r, double alpha, double mu2, int model2, int tangent, int relax,
                 double *W, double *P, double *C);
double det3(const double *F);
/* F^-T (row-major) given J = det F. */
void inv_transpose(const double *F, double J, double *FiT);
/* C (81) symmetrised in (J, L) as the 9 x 6 array projected_curvature reads. */
void symmetrised(const double *C, double *A);
/* The isochoric rank-one curvature at normal N, its softest unit a (Fi = F^-1). */
double projected_curvature(const double *Fi, const double *A, const double *N, double *a);
long clce_directors1(long N, int ns, const double *F, const double *n0, const double *ref,
                     double g1, double gd, double rtol, int iso, double *out);

#endif
