/* robomodel: forward dynamics' derivatives from M, h and dtau/dx, for one number type T:
 * `double` (one state) and `lanes_t` (LANES states, lane by lane). A template that
 * robomodel.compiled.derivatives_module pastes into derivatives.c once per type, with
 * `@T@` the type and `@S@` the suffix of the names (`` or `_lanes`): the same operations in
 * the same order for both, so a batch's results are the one-state results bit for bit;
 * `@TARGETS@` compiles the lanes' functions for the CPU the lanes kernels are (lanes.h). */

/* M's Cholesky factor L in place (lower triangle); 0, or 1 + the first lane where M is not
 * positive definite. */
static @TARGETS@ int factor@S@(@T@ *M)
{
    for (int j = 0; j < NDOF; j++) {
        @T@ d = M[j * NDOF + j];
        for (int k = 0; k < j; k++)
            d -= M[j * NDOF + k] * M[j * NDOF + k];
        int bad = not_positive@S@(d);
        if (bad)
            return bad;
        d = root@S@(d);
        M[j * NDOF + j] = d;
        for (int i = j + 1; i < NDOF; i++) {
            @T@ s = M[i * NDOF + j];
            for (int k = 0; k < j; k++)
                s -= M[i * NDOF + k] * M[j * NDOF + k];
            M[i * NDOF + j] = s / d;
        }
    }
    return 0;
}

/* x = M^-1 x with the factor L in M's lower triangle and the reciprocals r of its diagonal
 * (a product where a division would be a chain of slow ones). */
static @TARGETS@ void resolve@S@(const @T@ *L, const @T@ *r, @T@ *x)
{
    for (int i = 0; i < NDOF; i++) {
        @T@ s = x[i];
        for (int k = 0; k < i; k++)
            s -= L[i * NDOF + k] * x[k];
        x[i] = s * r[i];
    }
    for (int i = NDOF - 1; i >= 0; i--) {
        @T@ s = x[i];
        for (int k = i + 1; k < NDOF; k++)
            s -= L[k * NDOF + i] * x[k];
        x[i] = s * r[i];
    }
}

/* The reciprocals of the factor's diagonal. */
static @TARGETS@ void reciprocals@S@(const @T@ *L, @T@ *r)
{
    for (int i = 0; i < NDOF; i++)
        r[i] = 1.0 / L[i * NDOF + i];
}

/* q'' = M^-1 (tau - h) into x, M's factor left in its lower triangle; as factor@S@. */
static @TARGETS@ int accelerations@S@(@T@ *M, const @T@ *h, const @T@ *tau, @T@ *x)
{
    int bad = factor@S@(M);
    if (bad)
        return bad;
    @T@ r[NDOF];
    reciprocals@S@(M, r);
    for (int i = 0; i < NDOF; i++)
        x[i] = tau[i] - h[i];
    resolve@S@(M, r, x);
    return 0;
}

/* From the factor and dtau/dq, dtau/dqd at q'': M^-1, dqdd/dq = -M^-1 dtau/dq and
 * dqdd/dqd = -M^-1 dtau/dqd. */
static @TARGETS@ void divided@S@(const @T@ *L, const @T@ *tq, const @T@ *tqd, @T@ *dq, @T@ *dqd,
                       @T@ *minv)
{
    @T@ col[NDOF], r[NDOF];
    reciprocals@S@(L, r);
    for (int j = 0; j < NDOF; j++) {
        for (int i = 0; i < NDOF; i++)
            col[i] = (@T@){0} + (i == j ? 1.0 : 0.0);
        resolve@S@(L, r, col);
        for (int i = 0; i < NDOF; i++)
            minv[i * NDOF + j] = col[i];
    }
    for (int i = 0; i < NDOF; i++)
        for (int j = 0; j < NDOF; j++) {
            @T@ a = (@T@){0}, b = (@T@){0};
            for (int k = 0; k < NDOF; k++) {
                a += minv[i * NDOF + k] * tq[k * NDOF + j];
                b += minv[i * NDOF + k] * tqd[k * NDOF + j];
            }
            dq[i * NDOF + j] = -a;
            dqd[i * NDOF + j] = -b;
        }
}
