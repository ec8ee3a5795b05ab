/* robomodel runtime: what every compiled robot shares, built once per robomodel version.
 *
 * A robot's module (csrc/kernels.c) holds only its kernels and publishes them as one table
 * (csrc/kernel_table.h). This module binds such a table as a Python object, `Kernels`: its
 * methods call one kernel on one state or a batch (runtime_bindings.c), run the DOP853 / RK4
 * integrator of the equations of motion with its guardrails, friction modes and dense output
 * (runtime_integrator.c), and many runs in one call (runtime_batch.c); and, for any path, the
 * passes of a time-optimal parameterisation (runtime_reachability.c). Nothing here depends on the
 * robot: sizes are the table's, arrays are allocated per call or live on the stack as
 * variable-length arrays.
 *
 * This file is a template: robomodel.compiled.codegen fills in the `@...@` markers (the
 * module name, the table's header, the Cholesky solve, the DOP853 coefficients and the
 * integrator's enums from robomodel.compiled.integrator) and
 * robomodel.compiled.kernel_cache compiles the result. Arrays are row-major doubles in SI
 * units.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <structmember.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

@KERNEL_TABLE@

@COEFFICIENTS@

@CHOLESKY@

/* Statuses (STATUS_*) and force kinds (FORCE_*), from robomodel.compiled.integrator. */
@INTEGRATOR_ENUMS@

/* The most run-time parameters a table may have (the callbacks save them on the stack). */
#define MAX_PARAMETERS 4096

/* ---- the bound kernels --------------------------------------------------------------- */

typedef struct {
    PyObject_HEAD
    const robomodel_kernels *k;
    PyObject *capsule; /* the table's capsule (CPython never unloads an extension module) */
    double *values;    /* the run-time parameters this binding computes at, or NULL */
    int ndof, nparam, ny, has_friction;
} KernelsObject;

/* Before a call: this thread's run-time parameters are the binding's (another binding of
 * the same module may have set others). */
static inline void use_values(const KernelsObject *self)
{
    if (self->values != NULL)
        self->k->set_parameters(self->values);
}

@BINDINGS@

@INTEGRATOR@

@BATCH@

@REACHABILITY@

/* ---- the type and the module ----------------------------------------------------------- */

static PyObject *kernels_new(PyTypeObject *type, PyObject *args, PyObject *kwargs)
{
    static char *kw[] = {"kernels", "values", NULL};
    PyObject *capsule, *values_obj = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|O", kw, &capsule, &values_obj))
        return NULL;
    if (!PyCapsule_IsValid(capsule, "robomodel.kernels")) {
        PyErr_SetString(PyExc_TypeError,
                        "kernels must be the capsule `kernels` of a robot's compiled module");
        return NULL;
    }
    const robomodel_kernels *k = PyCapsule_GetPointer(capsule, "robomodel.kernels");
    /* The state's width follows the friction flag and rhs() the friction kernel: the two
     * must agree, or the work of friction would be written past the state. */
    int friction = (k->flags & KERNELS_HAVE_FRICTION) != 0;
    if (k->abi != ROBOMODEL_KERNEL_TABLE_ABI || k->ndof < 1 || k->nparam < 0 ||
        k->nparam > MAX_PARAMETERS || friction != (k->friction != NULL) ||
        ((k->flags & KERNELS_HAVE_BATCH) != 0) != (k->forward_batch != NULL)) {
        PyErr_Format(PyExc_ValueError,
                     "the kernels' table (ABI %d, %d joints, %d parameters) is not one this "
                     "runtime reads (ABI %d)",
                     k->abi, k->ndof, k->nparam, ROBOMODEL_KERNEL_TABLE_ABI);
        return NULL;
    }
    KernelsObject *self = (KernelsObject *)type->tp_alloc(type, 0);
    if (self == NULL)
        return NULL;
    self->k = k;
    Py_INCREF(capsule);
    self->capsule = capsule;
    self->ndof = k->ndof;
    self->nparam = k->nparam;
    self->has_friction = (k->flags & KERNELS_HAVE_FRICTION) != 0;
    self->ny = 2 * k->ndof + 1 + self->has_friction;
    if (values_obj != Py_None) {
        PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(values_obj, NPY_DOUBLE, 1, 1,
                                                            NPY_ARRAY_IN_ARRAY);
        if (a == NULL || PyArray_SIZE(a) != k->nparam) {
            if (a != NULL)
                PyErr_Format(PyExc_ValueError, "values must have %d entries, got %zd",
                             k->nparam, (Py_ssize_t)PyArray_SIZE(a));
            Py_XDECREF(a);
            Py_DECREF(self);
            return NULL;
        }
        if (k->nparam > 0) {
            self->values = malloc((size_t)k->nparam * sizeof(double));
            if (self->values == NULL) {
                Py_DECREF(a);
                Py_DECREF(self);
                return PyErr_NoMemory();
            }
            memcpy(self->values, PyArray_DATA(a), (size_t)k->nparam * sizeof(double));
        }
        Py_DECREF(a);
    }
    return (PyObject *)self;
}

static void kernels_dealloc(KernelsObject *self)
{
    free(self->values);
    Py_XDECREF(self->capsule);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyMemberDef KERNELS_MEMBERS[] = {
    {"ndof", T_INT, offsetof(KernelsObject, ndof), READONLY, "n, the joints"},
    {"nparam", T_INT, offsetof(KernelsObject, nparam), READONLY,
     "the run-time parameters the kernels read"},
    {"ny", T_INT, offsetof(KernelsObject, ny), READONLY,
     "the integrator's state: q, q', W (and W_f where the joints have friction)"},
    {"has_friction", T_INT, offsetof(KernelsObject, has_friction), READONLY,
     "1 where the kernels have friction (the integrator then carries its work W_f)"},
    {NULL, 0, 0, 0, NULL},
};

#define FASTCALL(name, doc) \
    {#name, (PyCFunction)(void (*)(void))py_##name, METH_FASTCALL, doc}

static PyMethodDef KERNELS_METHODS[] = {
    FASTCALL(mass_matrix, "mass_matrix(q) -> M, (n, n) or (N, n, n)"),
    FASTCALL(coriolis_matrix, "coriolis_matrix(q, qd) -> C, (n, n) or (N, n, n)"),
    FASTCALL(gravity, "gravity(q) -> g, (n,) or (N, n)"),
    FASTCALL(bias, "bias(q, qd) -> h = C qd + g + F, (n,) or (N, n)"),
    FASTCALL(forward_dynamics, "forward_dynamics(q, qd, tau) -> qdd, (n,) or (N, n)"),
    FASTCALL(inverse_dynamics, "inverse_dynamics(q, qd, qdd) -> tau, (n,) or (N, n)"),
    FASTCALL(tool, "tool(q) -> gripper point in O_0, (3,) or (N, 3), m"),
    FASTCALL(jacobian, "jacobian(q) -> geometric Jacobian, (6, n) or (N, 6, n)"),
    FASTCALL(frames, "frames(q) -> A_0i, (n, 4, 4) or (N, n, 4, 4)"),
    FASTCALL(energy, "energy(q, qd) -> (T, P), (2,) or (N, 2), J"),
    FASTCALL(jacobian_dot_qd,
             "jacobian_dot_qd(q, qd) -> J' q', the tool point's and last link's acceleration "
             "at q'' = 0 without gravity, (6,) or (N, 6), m/s^2 and rad/s^2"),
    {"integrate", (PyCFunction)(void (*)(void))py_integrate, METH_VARARGS | METH_KEYWORDS,
     "integrate(...) -> dict; see robomodel.studies.simulation"},
    {"integrate_batch", (PyCFunction)(void (*)(void))py_integrate_batch,
     METH_VARARGS | METH_KEYWORDS,
     "integrate_batch(...) -> dict of the runs' rows and outcomes; see robomodel.studies.batch"},
    {"set_parameters", (PyCFunction)py_set_parameters, METH_O,
     "set_parameters(p): this thread's run-time parameters, (nparam,)"},
    {"parameters", (PyCFunction)py_get_parameters, METH_NOARGS,
     "parameters() -> this thread's run-time parameters, (nparam,)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject KernelsType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "@MODULE@.Kernels",
    .tp_basicsize = sizeof(KernelsObject),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Kernels(kernels, values=None): a robot's kernel table (the capsule of its "
              "compiled module) bound for calls, at the run-time parameters `values`",
    .tp_new = kernels_new,
    .tp_dealloc = (destructor)kernels_dealloc,
    .tp_methods = KERNELS_METHODS,
    .tp_members = KERNELS_MEMBERS,
};

static PyMethodDef MODULE_FUNCTIONS[] = {
    {"reachability", (PyCFunction)py_reachability, METH_VARARGS,
     "reachability(alpha, beta, gamma, ds, cap, slack) -> (x, u, sets, failed); see "
     "robomodel.studies.time_optimal"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef MODULE = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1,
                                    MODULE_FUNCTIONS};

PyMODINIT_FUNC PyInit_@MODULE@(void)
{
    import_array();
    if (PyType_Ready(&KernelsType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&MODULE);
    if (m == NULL)
        return NULL;
    Py_INCREF(&KernelsType);
    if (PyModule_AddObject(m, "Kernels", (PyObject *)&KernelsType) < 0) {
        Py_DECREF(&KernelsType);
        Py_DECREF(m);
        return NULL;
    }
    PyModule_AddIntConstant(m, "KERNEL_TABLE_ABI", ROBOMODEL_KERNEL_TABLE_ABI);
    return m;
}
