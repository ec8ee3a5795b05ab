/* robomodel: the Cholesky solve of forward dynamics, shared by the extension module and the
 * standalone C export (robomodel.compiled.codegen pastes it in; NDOF is the joint count). */
/* Solve M x = b in place (M overwritten by its Cholesky factor); 1 if M is not positive
 * definite. */
static int cholesky_solve(double *M, double *b)
{
    for (int j = 0; j < NDOF; j++) {
        double d = M[j * NDOF + j];
        for (int k = 0; k < j; k++)
            d -= M[j * NDOF + k] * M[j * NDOF + k];
        if (!(d > 0.0))
            return 1;
        d = sqrt(d);
        M[j * NDOF + j] = d;
        for (int i = j + 1; i < NDOF; i++) {
            double s = M[i * NDOF + j];
            for (int k = 0; k < j; k++)
                s -= M[i * NDOF + k] * M[j * NDOF + k];
            M[i * NDOF + j] = s / d;
        }
    }
    for (int i = 0; i < NDOF; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++)
            s -= M[i * NDOF + k] * b[k];
        b[i] = s / M[i * NDOF + i];
    }
    for (int i = NDOF - 1; i >= 0; i--) {
        double s = b[i];
        for (int k = i + 1; k < NDOF; k++)
            s -= M[k * NDOF + i] * b[k];
        b[i] = s / M[i * NDOF + i];
    }
    return 0;
}
