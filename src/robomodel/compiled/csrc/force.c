/* robomodel generalized forces Q(t, q, q') compiled from expressions, handed to a model's
 * integrator as a capsule. A template: robomodel.compiled.codegen fills in `@NAME@` markers. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

static void force(double t, const double *q, const double *qd, double *Q)
{
    (void)t;
    (void)q;
    (void)qd;
@FORCE@
}

static struct PyModuleDef MODULE = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1, NULL};

PyMODINIT_FUNC PyInit_@MODULE@(void)
{
    PyObject *m = PyModule_Create(&MODULE);
    if (m == NULL)
        return NULL;
    if (PyModule_AddObject(m, "force", PyCapsule_New((void *)force, "robomodel.force", NULL))) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
