/* Reachability analysis of a path parameterisation (TOPP-RA): the backward pass of
 * controllable sets and the forward pass of the largest s-acceleration, for
 * robomodel.studies.time_optimal (which holds the numpy version of the same passes: the
 * reference the tests compare with, and the fallback where no compiler works).
 *
 * Interval i of the grid has rows  alpha u + beta x <= gamma  in its (u_i, x_i), x = s-dot^2,
 * u = s-ddot, and x_{i+1} = x_i + 2 ds_i u_i. Each controllable set is the x-interval of a
 * linear programme in (u, x), solved exactly: the bounds on u are affine in x, so the
 * feasible x is where every lower bound is below every upper one. */

/* The x in [lo, hi] for which some u meets every row (and the two landing rows); returns 0
 * where none holds. */
static int reach_interval(const double *a, const double *b, const double *g, int rows,
                          double two, double lo_next, double hi_next, double *lo, double *hi)
{
    double l = *lo, h = *hi;
    for (int k = 0; k < rows + 2; k++) { /* rows on x alone */
        double ak = k < rows ? a[k] : (k == rows ? two : -two);
        double bk = k < rows ? b[k] : (k == rows ? 1.0 : -1.0);
        double gk = k < rows ? g[k] : (k == rows ? hi_next : -lo_next);
        if (ak != 0.0)
            continue;
        if (bk > 0.0)
            h = fmin(h, gk / bk);
        else if (bk < 0.0)
            l = fmax(l, gk / bk);
        else if (gk < 0.0)
            return 0;
    }
    for (int j = 0; j < rows + 2; j++) { /* u >= p_L + r_L x */
        double aj = j < rows ? a[j] : (j == rows ? two : -two);
        if (!(aj < 0.0))
            continue;
        double bj = j < rows ? b[j] : (j == rows ? 1.0 : -1.0);
        double gj = j < rows ? g[j] : (j == rows ? hi_next : -lo_next);
        double pl = gj / aj, rl = -bj / aj;
        for (int k = 0; k < rows + 2; k++) { /* u <= p_U + r_U x */
            double ak = k < rows ? a[k] : (k == rows ? two : -two);
            if (!(ak > 0.0))
                continue;
            double bk = k < rows ? b[k] : (k == rows ? 1.0 : -1.0);
            double gk = k < rows ? g[k] : (k == rows ? hi_next : -lo_next);
            double slope = rl - (-bk / ak), room = gk / ak - pl;
            if (slope > 0.0)
                h = fmin(h, room / slope);
            else if (slope < 0.0)
                l = fmax(l, room / slope);
            else if (room < 0.0)
                return 0;
        }
    }
    *lo = l;
    *hi = h;
    return 1;
}

/* The u meeting every row at this x (the landing rows included). */
static void reach_u_range(const double *a, const double *b, const double *g, int rows, double x,
                          double *low, double *high)
{
    double l = -INFINITY, h = INFINITY;
    for (int k = 0; k < rows; k++) {
        if (a[k] > 0.0)
            h = fmin(h, (g[k] - b[k] * x) / a[k]);
        else if (a[k] < 0.0)
            l = fmax(l, (g[k] - b[k] * x) / a[k]);
    }
    *low = l;
    *high = h;
}

static PyObject *py_reachability(PyObject *module, PyObject *args)
{
    (void)module;
    PyObject *oa, *ob, *og, *os, *oc;
    double slack;
    if (!PyArg_ParseTuple(args, "OOOOOd", &oa, &ob, &og, &os, &oc, &slack))
        return NULL;
    const int flags = NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED;
    PyArrayObject *A = (PyArrayObject *)PyArray_FROMANY(oa, NPY_DOUBLE, 2, 2, flags);
    PyArrayObject *B = (PyArrayObject *)PyArray_FROMANY(ob, NPY_DOUBLE, 2, 2, flags);
    PyArrayObject *G = (PyArrayObject *)PyArray_FROMANY(og, NPY_DOUBLE, 2, 2, flags);
    PyArrayObject *S = (PyArrayObject *)PyArray_FROMANY(os, NPY_DOUBLE, 1, 1, flags);
    PyArrayObject *C = (PyArrayObject *)PyArray_FROMANY(oc, NPY_DOUBLE, 1, 1, flags);
    PyObject *result = NULL;
    PyArrayObject *X = NULL, *U = NULL, *K = NULL;
    if (A == NULL || B == NULL || G == NULL || S == NULL || C == NULL)
        goto done;
    npy_intp stages = PyArray_DIM(A, 0), rows = PyArray_DIM(A, 1);
    if (PyArray_DIM(B, 0) != stages || PyArray_DIM(G, 0) != stages || PyArray_DIM(B, 1) != rows ||
        PyArray_DIM(G, 1) != rows || PyArray_DIM(S, 0) != stages ||
        PyArray_DIM(C, 0) != stages + 1 || stages < 1) {
        PyErr_SetString(PyExc_ValueError, "reachability: inconsistent shapes");
        goto done;
    }
    npy_intp m = stages + 1, two_dims[2] = {m, 2};
    X = (PyArrayObject *)PyArray_ZEROS(1, &m, NPY_DOUBLE, 0);
    U = (PyArrayObject *)PyArray_ZEROS(1, &stages, NPY_DOUBLE, 0);
    K = (PyArrayObject *)PyArray_ZEROS(2, two_dims, NPY_DOUBLE, 0);
    if (X == NULL || U == NULL || K == NULL)
        goto done;
    const double *a = PyArray_DATA(A), *b = PyArray_DATA(B), *g = PyArray_DATA(G);
    const double *ds = PyArray_DATA(S), *cap = PyArray_DATA(C);
    double *x = PyArray_DATA(X), *u = PyArray_DATA(U), *sets = PyArray_DATA(K);
    long failed = -1;
    Py_BEGIN_ALLOW_THREADS;
    for (npy_intp i = stages - 1; i >= 0; i--) { /* backward: the controllable sets */
        double lo = 0.0, hi = cap[i];
        int ok = reach_interval(a + i * rows, b + i * rows, g + i * rows, (int)rows, 2 * ds[i],
                                sets[2 * (i + 1)], fmin(sets[2 * (i + 1) + 1], 1e300), &lo, &hi);
        if (!ok || lo > hi + slack * fmax(1.0, fabs(hi))) {
            failed = (long)i;
            break;
        }
        sets[2 * i] = lo;
        sets[2 * i + 1] = fmax(lo, hi);
    }
    if (failed < 0 && sets[0] > slack)
        failed = 0;
    if (failed < 0) {
        for (npy_intp i = 0; i < stages; i++) { /* forward: the largest u */
            double two = 2 * ds[i], low, high;
            const double lo_next = sets[2 * (i + 1)], hi_next = sets[2 * (i + 1) + 1];
            reach_u_range(a + i * rows, b + i * rows, g + i * rows, (int)rows, x[i], &low, &high);
            high = fmin(high, (hi_next - x[i]) / two);
            low = fmax(low, (lo_next - x[i]) / two);
            double next = x[i] + two * (high >= low ? high : low);
            next = fmin(fmax(next, lo_next), hi_next);
            x[i + 1] = next;
            u[i] = (next - x[i]) / two;
        }
    }
    Py_END_ALLOW_THREADS;
    result = Py_BuildValue("OOOl", X, U, K, failed);
done:
    Py_XDECREF(A);
    Py_XDECREF(B);
    Py_XDECREF(G);
    Py_XDECREF(S);
    Py_XDECREF(C);
    Py_XDECREF(X);
    Py_XDECREF(U);
    Py_XDECREF(K);
    return result;
}
