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

@KERNELS@

@CHOLESKY@

/* x = M^-1 x with the factor L that cholesky_solve left in M's lower triangle. */
static void cholesky_resolve(const double *L, double *x)
{
    for (int i = 0; i < NDOF; i++) {
        double s = x[i];
        for (int k = 0; k < i; k++)
            s -= L[i * NDOF + k] * x[k];
        x[i] = s / L[i * NDOF + i];
    }
    for (int i = NDOF - 1; i >= 0; i--) {
        double s = x[i];
        for (int k = i + 1; k < NDOF; k++)
            s -= L[k * NDOF + i] * x[k];
        x[i] = s / L[i * NDOF + i];
    }
}

/* dtau/dq and dtau/dqd at (q, qd, qdd). */
static void id_derivatives(const double *q, const double *qd, const double *qdd, double *dq,
                           double *dqd)
{
    memset(dq, 0, sizeof(double) * NN);
    memset(dqd, 0, sizeof(double) * NN);
    k_id_derivatives(q, qd, qdd, dq, dqd);
}

/* dqdd/dq = -M^-1 dtau/dq and dqdd/dqd = -M^-1 dtau/dqd at qdd = M^-1 (tau - h), and M^-1;
 * 1 where M is not positive definite. */
static int fd_derivatives(const double *q, const double *qd, const double *tau, double *dq,
                          double *dqd, double *minv)
{
    double M[NN], x[NDOF], tq[NN], tqd[NN], col[NDOF];
    memset(M, 0, sizeof M);
    memset(x, 0, sizeof x);
    k_mass(q, M); /* the lower triangle, which is all cholesky_solve reads */
    k_bias(q, qd, x);
    for (int i = 0; i < NDOF; i++)
        x[i] = tau[i] - x[i];
    if (cholesky_solve(M, x, NDOF))
        return 1;
    id_derivatives(q, qd, x, tq, tqd);
    for (int j = 0; j < NDOF; j++) {
        for (int i = 0; i < NDOF; i++)
            col[i] = i == j ? 1.0 : 0.0;
        cholesky_resolve(M, col);
        for (int i = 0; i < NDOF; i++)
            minv[i * NDOF + j] = col[i];
    }
    for (int i = 0; i < NDOF; i++)
        for (int j = 0; j < NDOF; j++) {
            double a = 0.0, b = 0.0;
            for (int k = 0; k < NDOF; k++) {
                a += minv[i * NDOF + k] * tq[k * NDOF + j];
                b += minv[i * NDOF + k] * tqd[k * NDOF + j];
            }
            dq[i * NDOF + j] = -a;
            dqd[i * NDOF + j] = -b;
        }
    return 0;
}

static void gravity_derivative(const double *q, double *dq)
{
    memset(dq, 0, sizeof(double) * NN);
    k_gravity_derivative(q, dq);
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
    for (npy_intp i = 0; i < count; i++)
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
    for (npy_intp i = 0; i < count; i++)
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
    for (npy_intp i = 0; i < count; i++)
        gravity_derivative(q + i * NDOF, o[0] + i * NN);
    Py_END_ALLOW_THREADS;
    return finish(1, arr, 1, out, 1);
}

static PyMethodDef METHODS[] = {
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
