/* robomodel runtime: one kernel on one state (arrays of n) or a batch (arrays N x n).
 * A part of csrc/runtime.c (runtime_source pastes it in). */

typedef int (*kernel_call)(const robomodel_kernels *k, const double *const *in, double *out);

static int c_mass(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->mass(in[0], out);
    return 0;
}
static int c_coriolis(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->coriolis(in[0], in[1], out);
    return 0;
}
static int c_gravity(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->gravity(in[0], out);
    return 0;
}
static int c_bias(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->bias(in[0], in[1], out);
    return 0;
}
static int c_forward(const robomodel_kernels *k, const double *const *in, double *out)
{
    return k->forward(in[0], in[1], in[2], out);
}
static int c_inverse(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->inverse(in[0], in[1], in[2], out);
    return 0;
}
static int c_tool(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->tool(in[0], out);
    return 0;
}
static int c_jacobian(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->jacobian(in[0], out);
    return 0;
}
static int c_jacobian_dot_qd(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->jacobian_dot_qd(in[0], in[1], out);
    return 0;
}
static int c_frames(const robomodel_kernels *k, const double *const *in, double *out)
{
    k->frames(in[0], out);
    return 0;
}

/* (T, P): T = q'.M q' / 2 and P(q), J. */
static int c_energy(const robomodel_kernels *k, const double *const *in, double *out)
{
    const int n = k->ndof;
    double M[n * n], t = 0.0;
    k->mass(in[0], M);
    for (int i = 0; i < n; i++) {
        double s = 0.0;
        for (int j = 0; j < n; j++)
            s += M[i * n + j] * in[1][j];
        t += in[1][i] * s;
    }
    out[0] = 0.5 * t;
    k->potential(in[0], out + 1);
    return 0;
}

#define N_JOINTS (-1) /* an output dimension of n */

typedef struct {
    const char *name;
    kernel_call fn;
    int batch; /* batches go by the table's forward_batch, where it has one */
    int nin;
    const char *args[3];
    int out_nd;
    int out_dims[3]; /* N_JOINTS: n */
    const char *failure;
} kernel_spec;

static const kernel_spec SPECS[] = {
    {"mass_matrix", c_mass, 0, 1, {"q"}, 2, {N_JOINTS, N_JOINTS}, NULL},
    {"coriolis_matrix", c_coriolis, 0, 2, {"q", "qd"}, 2, {N_JOINTS, N_JOINTS}, NULL},
    {"gravity", c_gravity, 0, 1, {"q"}, 1, {N_JOINTS}, NULL},
    {"bias", c_bias, 0, 2, {"q", "qd"}, 1, {N_JOINTS}, NULL},
    {"forward_dynamics", c_forward, 1, 3, {"q", "qd", "tau"}, 1, {N_JOINTS},
     "the mass matrix is not positive definite"},
    {"inverse_dynamics", c_inverse, 0, 3, {"q", "qd", "qdd"}, 1, {N_JOINTS}, NULL},
    {"tool", c_tool, 0, 1, {"q"}, 1, {3}, NULL},
    {"jacobian", c_jacobian, 0, 1, {"q"}, 2, {6, N_JOINTS}, NULL},
    {"frames", c_frames, 0, 1, {"q"}, 3, {N_JOINTS, 4, 4}, NULL},
    {"energy", c_energy, 0, 2, {"q", "qd"}, 1, {2}, NULL},
    {"jacobian_dot_qd", c_jacobian_dot_qd, 0, 2, {"q", "qd"}, 1, {6}, NULL},
};

/* The inputs as C arrays of n doubles per state; the batch size in *batch (-1: one state).
 * -1 with an exception naming the argument where one is not such an array. */
static int kernel_inputs(const kernel_spec *s, int n, PyObject *const *args,
                         PyArrayObject **arr, const double **ptr, npy_intp *batch)
{
    *batch = -1;
    for (int k = 0; k < s->nin; k++) {
        PyObject *a = args[k];
        if (PyArray_CheckExact(a) && PyArray_TYPE((PyArrayObject *)a) == NPY_DOUBLE &&
            PyArray_ISCARRAY_RO((PyArrayObject *)a)) {
            Py_INCREF(a);
            arr[k] = (PyArrayObject *)a;
        } else {
            arr[k] = (PyArrayObject *)PyArray_FROMANY(a, NPY_DOUBLE, 0, 0, NPY_ARRAY_IN_ARRAY);
            if (arr[k] == NULL) {
                PyErr_Clear();
                PyErr_Format(PyExc_ValueError, "%s: %s must be an array of real numbers",
                             s->name, s->args[k]);
                return -1;
            }
        }
        int nd = PyArray_NDIM(arr[k]);
        npy_intp *dims = PyArray_DIMS(arr[k]);
        npy_intp len = nd == 1 ? dims[0] : nd == 2 ? dims[1] : -1;
        npy_intp b = nd == 2 ? dims[0] : -1;
        if (len != n) {
            if (nd == 1 || nd == 2)
                PyErr_Format(PyExc_ValueError, "%s: %s must have %d entries per state, got %zd",
                             s->name, s->args[k], n, (Py_ssize_t)len);
            else
                PyErr_Format(PyExc_ValueError,
                             "%s: %s must be one state (%d,) or a batch (N, %d), got %d dimensions",
                             s->name, s->args[k], n, n, nd);
            return -1;
        }
        if (k == 0)
            *batch = b;
        else if (b != *batch) {
            PyErr_Format(PyExc_ValueError, "%s: %s and %s must hold the same number of states",
                         s->name, s->args[0], s->args[k]);
            return -1;
        }
        ptr[k] = (const double *)PyArray_DATA(arr[k]);
    }
    return 0;
}

/* The kernel over `count` states into o (each output `size` doubles); the first state
 * where it fails, or -1. */
static npy_intp kernel_loop(const kernel_spec *s, const robomodel_kernels *k,
                            const double **ptr, npy_intp count, npy_intp size, double *o)
{
    const int n = k->ndof;
    npy_intp bad = -1, i = 0;
    if (s->batch && k->forward_batch != NULL && size == n)
        return (npy_intp)k->forward_batch(ptr[0], ptr[1], ptr[2], o, (long)count);
    for (; i < count; i++) {
        const double *in[3] = {ptr[0] + i * n, s->nin > 1 ? ptr[1] + i * n : NULL,
                               s->nin > 2 ? ptr[2] + i * n : NULL};
        if (s->fn(k, in, o + i * size) && bad < 0)
            bad = i;
    }
    return bad;
}

static PyObject *call_kernel(KernelsObject *self, int which, PyObject *const *args,
                             Py_ssize_t nargs)
{
    const kernel_spec *s = &SPECS[which];
    const int n = self->ndof;
    PyArrayObject *arr[3] = {NULL, NULL, NULL};
    const double *ptr[3] = {NULL, NULL, NULL};
    PyArrayObject *out = NULL;
    npy_intp batch = -1;
    if (nargs != s->nin) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d arguments, got %zd", s->name, s->nin,
                     nargs);
        return NULL;
    }
    if (kernel_inputs(s, n, args, arr, ptr, &batch) < 0)
        goto fail;
    npy_intp dims[4], size = 1;
    int nd = s->out_nd, lead = batch < 0 ? 0 : 1;
    if (lead)
        dims[0] = batch;
    for (int d = 0; d < nd; d++) {
        dims[lead + d] = s->out_dims[d] == N_JOINTS ? n : s->out_dims[d];
        size *= dims[lead + d];
    }
    out = (PyArrayObject *)PyArray_SimpleNew(nd + lead, dims, NPY_DOUBLE);
    if (out == NULL)
        goto fail;
    use_values(self);
    npy_intp bad = kernel_loop(s, self->k, ptr, batch < 0 ? 1 : batch, size,
                               (double *)PyArray_DATA(out));
    if (bad >= 0) {
        if (batch < 0)
            PyErr_Format(PyExc_ValueError, "%s: %s at this state", s->name, s->failure);
        else
            PyErr_Format(PyExc_ValueError, "%s: %s at state %zd", s->name, s->failure,
                         (Py_ssize_t)bad);
        goto fail;
    }
    for (int k = 0; k < s->nin; k++)
        Py_XDECREF(arr[k]);
    return (PyObject *)out;
fail:
    for (int k = 0; k < 3; k++)
        Py_XDECREF(arr[k]);
    Py_XDECREF(out);
    return NULL;
}

#define BINDING(i, fname)                                                                 \
    static PyObject *py_##fname(KernelsObject *self, PyObject *const *args,              \
                                Py_ssize_t nargs)                                         \
    {                                                                                     \
        return call_kernel(self, i, args, nargs);                                         \
    }
BINDING(0, mass_matrix)
BINDING(1, coriolis_matrix)
BINDING(2, gravity)
BINDING(3, bias)
BINDING(4, forward_dynamics)
BINDING(5, inverse_dynamics)
BINDING(6, tool)
BINDING(7, jacobian)
BINDING(8, frames)
BINDING(9, energy)
BINDING(10, jacobian_dot_qd)

/* ---- this thread's run-time parameters ------------------------------------------------- */

/* Set this thread's run-time parameters from a vector of nparam numbers; -1 with an
 * exception where it is not one. */
static int set_parameters_from(const robomodel_kernels *k, PyObject *obj)
{
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 1, 1,
                                                        NPY_ARRAY_IN_ARRAY);
    if (a == NULL)
        return -1;
    if (PyArray_SIZE(a) != k->nparam) {
        PyErr_Format(PyExc_ValueError, "params must have %d entries, got %zd", k->nparam,
                     (Py_ssize_t)PyArray_SIZE(a));
        Py_DECREF(a);
        return -1;
    }
    k->set_parameters(PyArray_DATA(a));
    Py_DECREF(a);
    return 0;
}

static PyObject *py_set_parameters(KernelsObject *self, PyObject *obj)
{
    if (set_parameters_from(self->k, obj) < 0)
        return NULL;
    Py_RETURN_NONE;
}

static PyObject *py_get_parameters(KernelsObject *self, PyObject *unused)
{
    (void)unused;
    npy_intp dims[1] = {self->nparam};
    PyObject *a = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
    if (a != NULL && self->nparam > 0)
        self->k->get_parameters(PyArray_DATA((PyArrayObject *)a));
    return a;
}
