/* robomodel regressor Y(q, q', q'') of one robot: tau = Y pi, compiled from the symbolic
 * regressor (robomodel.symbolic.regressor). A template: robomodel.compiled.regressor_module
 * fills in the `@NAME@` markers. Y is row-major, NDOF x NCOLUMNS doubles (NCOLUMNS: its columns,
 * the parameters pi of tau = Y pi; not the run-time parameters of module.c). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>

#define NDOF @NDOF@
#define NCOLUMNS @NCOLUMNS@
#define ROBOMODEL_NOINLINE __attribute__((noinline))

@KERNEL@

/* regressor(q, qd, qdd): arrays of NDOF (one state) or N x NDOF (a batch). */
static PyObject *py_regressor(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const char *const names[3] = {"q", "qd", "qdd"};
    PyArrayObject *arr[3] = {NULL, NULL, NULL};
    PyArrayObject *out = NULL;
    npy_intp batch = -1;
    (void)self;
    if (nargs != 3) {
        PyErr_Format(PyExc_TypeError, "regressor() takes 3 arguments, got %zd", nargs);
        return NULL;
    }
    for (int k = 0; k < 3; k++) {
        arr[k] = (PyArrayObject *)PyArray_FROMANY(args[k], NPY_DOUBLE, 1, 2, NPY_ARRAY_IN_ARRAY);
        if (arr[k] == NULL) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError,
                         "regressor: %s must be one state (%d,) or a batch (N, %d) of numbers",
                         names[k], NDOF, NDOF);
            goto fail;
        }
        int nd = PyArray_NDIM(arr[k]);
        npy_intp *dims = PyArray_DIMS(arr[k]);
        npy_intp b = nd == 2 ? dims[0] : -1;
        if (dims[nd - 1] != NDOF || (k > 0 && b != batch)) {
            PyErr_Format(PyExc_ValueError,
                         "regressor: %s must have shape (%d,) or (N, %d) like q", names[k], NDOF,
                         NDOF);
            goto fail;
        }
        if (k == 0)
            batch = b;
    }
    {
        npy_intp count = batch < 0 ? 1 : batch;
        npy_intp dims[3] = {batch, NDOF, NCOLUMNS};
        out = (PyArrayObject *)(batch < 0 ? PyArray_ZEROS(2, dims + 1, NPY_DOUBLE, 0)
                                          : PyArray_ZEROS(3, dims, NPY_DOUBLE, 0));
        if (out == NULL)
            goto fail;
        const double *q = PyArray_DATA(arr[0]), *qd = PyArray_DATA(arr[1]),
                     *qdd = PyArray_DATA(arr[2]);
        double *y = PyArray_DATA(out);
        for (npy_intp i = 0; i < count; i++)
            k_regressor(q + i * NDOF, qd + i * NDOF, qdd + i * NDOF, y + i * NDOF * NCOLUMNS);
    }
    for (int k = 0; k < 3; k++)
        Py_XDECREF(arr[k]);
    return (PyObject *)out;
fail:
    for (int k = 0; k < 3; k++)
        Py_XDECREF(arr[k]);
    Py_XDECREF(out);
    return NULL;
}

static PyMethodDef METHODS[] = {
    {"regressor", (PyCFunction)(void (*)(void))py_regressor, METH_FASTCALL,
     "Y(q, qd, qdd): (NDOF, NCOLUMNS), or (N, NDOF, NCOLUMNS) for a batch"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef MODULE = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1, METHODS};

PyMODINIT_FUNC PyInit_@MODULE@(void)
{
    import_array();
    return PyModule_Create(&MODULE);
}
