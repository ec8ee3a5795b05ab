/* robomodel: the one Cholesky solve, shared by a robot's kernels (forward dynamics where it
 * goes by M and h), the runtime (the free joints' system where friction holds others) and
 * the standalone C export; robomodel.compiled.codegen pastes it in. */
/* Solve M x = b in place for an m x m positive definite M (row-major; overwritten by its
 * Cholesky factor); 1 if M is not positive definite. */
static int cholesky_solve(double *M, double *b, int m)
{
    for (int j = 0; j < m; j++) {
        double d = M[j * m + j];
        for (int k = 0; k < j; k++)
            d -= M[j * m + k] * M[j * m + k];
        if (!(d > 0.0))
            return 1;
        d = sqrt(d);
        M[j * m + j] = d;
        for (int i = j + 1; i < m; i++) {
            double s = M[i * m + j];
            for (int k = 0; k < j; k++)
                s -= M[i * m + k] * M[j * m + k];
            M[i * m + j] = s / d;
        }
    }
    for (int i = 0; i < m; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++)
            s -= M[i * m + k] * b[k];
        b[i] = s / M[i * m + i];
    }
    for (int i = m - 1; i >= 0; i--) {
        double s = b[i];
        for (int k = i + 1; k < m; k++)
            s -= M[k * m + i] * b[k];
        b[i] = s / M[i * m + i];
    }
    return 0;
}
