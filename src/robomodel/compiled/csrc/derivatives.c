/* robomodel: exact derivatives of one robot's dynamics, compiled from the symbolic forward-mode
 * derivatives of the recursive Newton-Euler pass (robomodel.symbolic.derivatives). A template:
 * robomodel.compiled.derivatives_module fills in the `@NAME@` markers. Every matrix is
 * row-major, NDOF x NDOF doubles, row i: output i, column j: input j. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>
#include <string.h>

#define NDOF @NDOF@
#define NN (NDOF * NDOF)
#define ROBOMODEL_NOINLINE __attribute__((noinline))

/* Run-time parameters: the kernels' `param[k]`, one copy per thread (set_parameters). */
#define NPARAM @NPARAM@
#if NPARAM > 0
static __thread double param[NPARAM];
#endif

@LANES@

/* The `_lanes` functions are compiled for AVX2 on x86-64 (see lanes.h): a batch takes them
 * where the CPU runs it, the scalar ones state by state where not. */
#define ROBOMODEL_LANES_TARGETS ROBOMODEL_LANES_TARGET

/* The number-type helpers of derivatives_solve.c. */
static inline int not_positive(double d) { return !(d > 0.0); }
static inline double root(double d) { return sqrt(d); }
static inline __attribute__((always_inline)) int not_positive_lanes(lanes_t d)
{
    for (int k = 0; k < LANES; k++)
        if (!(d[k] > 0.0))
            return 1 + k;
    return 0;
}
ROBOMODEL_LANEWISE root_lanes(lanes_t d)
{
    for (int k = 0; k < LANES; k++)
        d[k] = sqrt(d[k]);
    return d;
}

@KERNELS@

@SOLVE@

@SOLVE_LANES@

/* The sines and cosines of the joint positions, each lane's pair in one call. */
static inline __attribute__((always_inline)) void trig(const lanes_t *x, lanes_t *sq, lanes_t *cq)
{
    for (int i = 0; i < NDOF; i++)
        lanes_sincos(x[i], &sq[i], &cq[i]);
}

/* dtau/dq and dtau/dqd at (q, qd, qdd). */
static void id_derivatives(const double *q, const double *qd, const double *qdd, double *dq,
                           double *dqd)
{
    memset(dq, 0, sizeof(double) * NN);
    memset(dqd, 0, sizeof(double) * NN);
    k_id_derivatives(q, qd, qdd, dq, dqd);
}

/* The same for LANES consecutive states. */
static ROBOMODEL_LANES_TARGETS void id_derivatives_lanes(const double *q, const double *qd,
                                                         const double *qdd, double *dq,
                                                         double *dqd)
{
    lanes_t x[NDOF], xd[NDOF], xdd[NDOF], sq[NDOF], cq[NDOF], tq[NN], tqd[NN];
    lanes_gather(q, NDOF, x);
    lanes_gather(qd, NDOF, xd);
    lanes_gather(qdd, NDOF, xdd);
    trig(x, sq, cq);
    k_id_derivatives_lanes(x, xd, xdd, sq, cq, tq, tqd);
    lanes_scatter(tq, NN, dq);
    lanes_scatter(tqd, NN, dqd);
}

/* dqdd/dq, dqdd/dqd and M^-1 at qdd = M^-1 (tau - h); 1 where M is not positive definite. */
static int fd_derivatives(const double *q, const double *qd, const double *tau, double *dq,
                          double *dqd, double *minv)
{
    double M[NN], h[NDOF], x[NDOF], tq[NN], tqd[NN];
    memset(M, 0, sizeof M);
    memset(h, 0, sizeof h);
    k_mass(q, M); /* the lower triangle, which is all the factor reads */
    k_bias(q, qd, h);
    if (accelerations(M, h, tau, x))
        return 1;
    id_derivatives(q, qd, x, tq, tqd);
    divided(M, tq, tqd, dq, dqd, minv);
    return 0;
}

/* The same for LANES consecutive states: 0, or 1 + the first of them where M is not
 * positive definite. */
static ROBOMODEL_LANES_TARGETS int fd_derivatives_lanes(const double *q, const double *qd,
                                                        const double *tau, double *dq,
                                                        double *dqd, double *minv)
{
    lanes_t x[NDOF], xd[NDOF], f[NDOF], M[NN], h[NDOF], xdd[NDOF], tq[NN], tqd[NN];
    lanes_t dx[NN], dxd[NN], inverse[NN], sq[NDOF], cq[NDOF];
    lanes_gather(q, NDOF, x);
    lanes_gather(qd, NDOF, xd);
    lanes_gather(tau, NDOF, f);
    trig(x, sq, cq); /* once for the three kernels */
    k_mass_lanes(x, sq, cq, M);
    k_bias_lanes(x, xd, sq, cq, h);
    int bad = accelerations_lanes(M, h, f, xdd);
    if (bad)
        return bad;
    k_id_derivatives_lanes(x, xd, xdd, sq, cq, tq, tqd);
    divided_lanes(M, tq, tqd, dx, dxd, inverse);
    lanes_scatter(dx, NN, dq);
    lanes_scatter(dxd, NN, dqd);
    lanes_scatter(inverse, NN, minv);
    return 0;
}

static void gravity_derivative(const double *q, double *dq)
{
    memset(dq, 0, sizeof(double) * NN);
    k_gravity_derivative(q, dq);
}

static ROBOMODEL_LANES_TARGETS void gravity_derivative_lanes(const double *q, double *dq)
{
    lanes_t x[NDOF], sq[NDOF], cq[NDOF], d[NN];
    lanes_gather(q, NDOF, x);
    trig(x, sq, cq);
    k_gravity_derivative_lanes(x, sq, cq, d);
    lanes_scatter(d, NN, dq);
}

/* The inputs as C arrays of NDOF doubles per state; the batch size in *batch (-1: one state).
 * -1 with an exception naming the argument where one is not such an array. */
static int inputs(const char *fn, const char *const *names, int nin, PyObject *const *args,
                  Py_ssize_t nargs, PyArrayObject **arr, npy_intp *batch)
{
    *batch = -1;
    if (nargs != nin) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d arguments, got %zd", fn, nin, nargs);
        return -1;
    }
    for (int k = 0; k < nin; k++) {
        arr[k] = (PyArrayObject *)PyArray_FROMANY(args[k], NPY_DOUBLE, 1, 2, NPY_ARRAY_IN_ARRAY);
        if (arr[k] == NULL) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError,
                         "%s: %s must be one state (%d,) or a batch (N, %d) of numbers", fn,
                         names[k], NDOF, NDOF);
            return -1;
        }
        int nd = PyArray_NDIM(arr[k]);
        npy_intp *dims = PyArray_DIMS(arr[k]);
        npy_intp b = nd == 2 ? dims[0] : -1;
        if (dims[nd - 1] != NDOF || (k > 0 && b != *batch)) {
            PyErr_Format(PyExc_ValueError, "%s: %s must have shape (%d,) or (N, %d) like %s", fn,
                         names[k], NDOF, NDOF, names[0]);
            return -1;
        }
        if (k == 0)
            *batch = b;
    }
    return 0;
}

/* nout new arrays of one NDOF x NDOF matrix per state. */
static int outputs(int nout, npy_intp batch, PyArrayObject **out, double **ptr)
{
    npy_intp dims[3] = {batch, NDOF, NDOF};
    for (int k = 0; k < nout; k++) {
        out[k] = (PyArrayObject *)(batch < 0 ? PyArray_SimpleNew(2, dims + 1, NPY_DOUBLE)
                                             : PyArray_SimpleNew(3, dims, NPY_DOUBLE));
        if (out[k] == NULL)
            return -1;
        ptr[k] = PyArray_DATA(out[k]);
    }
    return 0;
}

static PyObject *finish(int nin, PyArrayObject **arr, int nout, PyArrayObject **out, int ok)
{
    PyObject *result = NULL;
    for (int k = 0; k < nin; k++)
        Py_XDECREF(arr[k]);
    if (ok && nout == 1)
        return (PyObject *)out[0];
    if (ok)
        result = PyTuple_New(nout);
    for (int k = 0; k < nout; k++) {
        if (result != NULL)
            PyTuple_SET_ITEM(result, k, (PyObject *)out[k]);
        else
            Py_XDECREF(out[k]);
    }
    return result;
}

static PyObject *py_id(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const char *const names[3] = {"q", "qd", "qdd"};
    PyArrayObject *arr[3] = {NULL, NULL, NULL}, *out[2] = {NULL, NULL};
    double *o[2];
    npy_intp batch;
    (void)self;
    if (inputs("inverse_dynamics_derivatives", names, 3, args, nargs, arr, &batch) < 0 ||
        outputs(2, batch, out, o) < 0)
        return finish(3, arr, 2, out, 0);
    const double *q = PyArray_DATA(arr[0]), *qd = PyArray_DATA(arr[1]), *qdd = PyArray_DATA(arr[2]);
    npy_intp count = batch < 0 ? 1 : batch;
    Py_BEGIN_ALLOW_THREADS;
    npy_intp i = 0;
    for (; robomodel_lanes() && i + LANES <= count; i += LANES)
        id_derivatives_lanes(q + i * NDOF, qd + i * NDOF, qdd + i * NDOF, o[0] + i * NN,
                             o[1] + i * NN);
    for (; i < count; i++)
        id_derivatives(q + i * NDOF, qd + i * NDOF, qdd + i * NDOF, o[0] + i * NN, o[1] + i * NN);
    Py_END_ALLOW_THREADS;
    return finish(3, arr, 2, out, 1);
}

static PyObject *py_fd(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const char *const names[3] = {"q", "qd", "tau"};
    PyArrayObject *arr[3] = {NULL, NULL, NULL}, *out[3] = {NULL, NULL, NULL};
    double *o[3];
    npy_intp batch, bad = -1;
    (void)self;
    if (inputs("forward_dynamics_derivatives", names, 3, args, nargs, arr, &batch) < 0 ||
        outputs(3, batch, out, o) < 0)
        return finish(3, arr, 3, out, 0);
    const double *q = PyArray_DATA(arr[0]), *qd = PyArray_DATA(arr[1]), *tau = PyArray_DATA(arr[2]);
    npy_intp count = batch < 0 ? 1 : batch;
    Py_BEGIN_ALLOW_THREADS;
    npy_intp i = 0;
    for (; robomodel_lanes() && i + LANES <= count; i += LANES) {
        int failed = fd_derivatives_lanes(q + i * NDOF, qd + i * NDOF, tau + i * NDOF,
                                          o[0] + i * NN, o[1] + i * NN, o[2] + i * NN);
        if (failed && bad < 0)
            bad = i + failed - 1;
    }
    for (; i < count; i++)
        if (fd_derivatives(q + i * NDOF, qd + i * NDOF, tau + i * NDOF, o[0] + i * NN,
                           o[1] + i * NN, o[2] + i * NN) &&
            bad < 0)
            bad = i;
    Py_END_ALLOW_THREADS;
    if (bad >= 0) {
        if (batch < 0)
            PyErr_SetString(PyExc_ValueError, "forward_dynamics_derivatives: the mass matrix "
                                              "is not positive definite at this state");
        else
            PyErr_Format(PyExc_ValueError,
                         "forward_dynamics_derivatives: the mass matrix is not positive "
                         "definite at state %zd",
                         (Py_ssize_t)bad);
        return finish(3, arr, 3, out, 0);
    }
    return finish(3, arr, 3, out, 1);
}

static PyObject *py_g(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const char *const names[1] = {"q"};
    PyArrayObject *arr[1] = {NULL}, *out[1] = {NULL};
    double *o[1];
    npy_intp batch;
    (void)self;
    if (inputs("gravity_derivative", names, 1, args, nargs, arr, &batch) < 0 ||
        outputs(1, batch, out, o) < 0)
        return finish(1, arr, 1, out, 0);
    const double *q = PyArray_DATA(arr[0]);
    npy_intp count = batch < 0 ? 1 : batch;
    Py_BEGIN_ALLOW_THREADS;
    npy_intp i = 0;
    for (; robomodel_lanes() && i + LANES <= count; i += LANES)
        gravity_derivative_lanes(q + i * NDOF, o[0] + i * NN);
    for (; i < count; i++)
        gravity_derivative(q + i * NDOF, o[0] + i * NN);
    Py_END_ALLOW_THREADS;
    return finish(1, arr, 1, out, 1);
}

/* set_parameters(values): the NPARAM run-time parameters the calling thread's kernels read. */
static PyObject *py_set_parameters(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 1) {
        PyErr_Format(PyExc_TypeError, "set_parameters() takes 1 argument, got %zd", nargs);
        return NULL;
    }
    PyArrayObject *a =
        (PyArrayObject *)PyArray_FROMANY(args[0], NPY_DOUBLE, 1, 1, NPY_ARRAY_IN_ARRAY);
    if (a == NULL)
        return NULL;
    if (PyArray_DIM(a, 0) != NPARAM) {
        Py_DECREF(a);
        PyErr_Format(PyExc_ValueError, "set_parameters: %d values wanted", NPARAM);
        return NULL;
    }
#if NPARAM > 0
    memcpy(param, PyArray_DATA(a), sizeof param);
#endif
    Py_DECREF(a);
    Py_RETURN_NONE;
}

static PyMethodDef METHODS[] = {
    {"set_parameters", (PyCFunction)(void (*)(void))py_set_parameters, METH_FASTCALL,
     "the run-time parameters (NPARAM values) of this thread's calls"},
    {"inverse_dynamics_derivatives", (PyCFunction)(void (*)(void))py_id, METH_FASTCALL,
     "(dtau_dq, dtau_dqd) at (q, qd, qdd): (NDOF, NDOF) each, or (N, NDOF, NDOF) for a batch"},
    {"forward_dynamics_derivatives", (PyCFunction)(void (*)(void))py_fd, METH_FASTCALL,
     "(dqdd_dq, dqdd_dqd, Minv) at (q, qd, tau)"},
    {"gravity_derivative", (PyCFunction)(void (*)(void))py_g, METH_FASTCALL, "dg/dq at q"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef MODULE = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1, METHODS};

PyMODINIT_FUNC PyInit_@MODULE@(void)
{
    import_array();
    return PyModule_Create(&MODULE);
}
