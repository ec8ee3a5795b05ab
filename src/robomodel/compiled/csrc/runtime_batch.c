/* robomodel runtime: many runs in one call, without the GIL. A part of csrc/runtime.c
 * (runtime_source pastes it in), after the integrator. */

/* A 2-d array of doubles with `cols` columns and `rows` rows (rows < 0: any), or NULL with
 * an exception naming it. */
static PyArrayObject *as_matrix(PyObject *obj, npy_intp rows, npy_intp cols, const char *what)
{
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 2, 2,
                                                        NPY_ARRAY_IN_ARRAY);
    if (a == NULL)
        return NULL;
    if (PyArray_DIM(a, 1) != cols || (rows >= 0 && PyArray_DIM(a, 0) != rows)) {
        PyErr_Format(PyExc_ValueError, "%s must have shape (%zd, %zd), got (%zd, %zd)", what,
                     (Py_ssize_t)(rows >= 0 ? rows : PyArray_DIM(a, 0)), (Py_ssize_t)cols,
                     (Py_ssize_t)PyArray_DIM(a, 0), (Py_ssize_t)PyArray_DIM(a, 1));
        Py_DECREF(a);
        return NULL;
    }
    return a;
}

/* How one run of a batch ended. Each run's tool point at its last sample, and T, P at its
 * first and last, in the run's parameters: what a sweep's metrics need and only the run can
 * give cheaply. */
typedef struct {
    int status, joint, stiff;
    double t_stop, value, bound, h_last, hlamb;
    npy_intp steps, rejected, nfev, switches;
    double tool_end[3], energy_start[2], energy_end[2];
    char message[512];
} batch_outcome;

/* The runs' outcomes as arrays, one field of batch_outcome each (NULL with an exception). */
#define OUTCOME_ARRAY(field, type, npy)                                                      \
    static PyObject *outcome_##field(const batch_outcome *b, npy_intp count)                 \
    {                                                                                        \
        npy_intp dims[1] = {count};                                                          \
        PyObject *a = PyArray_SimpleNew(1, dims, npy);                                       \
        if (a != NULL)                                                                       \
            for (npy_intp k = 0; k < count; k++)                                             \
                ((type *)PyArray_DATA((PyArrayObject *)a))[k] = b[k].field;                  \
        return a;                                                                            \
    }
OUTCOME_ARRAY(status, int, NPY_INT)
OUTCOME_ARRAY(joint, int, NPY_INT)
OUTCOME_ARRAY(stiff, int, NPY_INT)
OUTCOME_ARRAY(t_stop, double, NPY_DOUBLE)
OUTCOME_ARRAY(value, double, NPY_DOUBLE)
OUTCOME_ARRAY(bound, double, NPY_DOUBLE)
OUTCOME_ARRAY(h_last, double, NPY_DOUBLE)
OUTCOME_ARRAY(hlamb, double, NPY_DOUBLE)
OUTCOME_ARRAY(steps, npy_intp, NPY_INTP)
OUTCOME_ARRAY(rejected, npy_intp, NPY_INTP)
OUTCOME_ARRAY(nfev, npy_intp, NPY_INTP)
OUTCOME_ARRAY(switches, npy_intp, NPY_INTP)

/* A (count, width) array of one vector field of batch_outcome. */
static PyObject *outcome_rows(const batch_outcome *b, npy_intp count, size_t offset, int width)
{
    npy_intp dims[2] = {count, width};
    PyObject *a = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    if (a != NULL)
        for (npy_intp k = 0; k < count; k++)
            memcpy((double *)PyArray_DATA((PyArrayObject *)a) + k * width,
                   (const char *)&b[k] + offset, (size_t)width * sizeof(double));
    return a;
}

static PyObject *outcome_messages(const batch_outcome *b, npy_intp count)
{
    PyObject *list = PyList_New(count);
    for (npy_intp k = 0; list != NULL && k < count; k++) {
        PyObject *m = PyUnicode_DecodeUTF8(b[k].message, strlen(b[k].message), "replace");
        if (m == NULL) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, k, m);
    }
    return list;
}

/* The batch's dict: every row of every run (t, y, Q, qdd), where each run's rows begin
 * (offsets, count + 1) and the outcomes; NULL with an exception. */
static PyObject *batch_result(const output_t *out, const npy_intp *offsets,
                              const batch_outcome *b, npy_intp count)
{
    const int n = out->n, ny = out->ny, row = out->row;
    const char *names[] = {"t",        "y",         "Q",        "qdd",    "offsets",
                           "status",   "joint",     "stiff",    "t_stop", "value",
                           "bound",    "h",         "hlamb",    "steps",  "rejected",
                           "nfev",     "switches",  "message",  "tool_end",
                           "energy_start", "energy_end"};
    npy_intp odims[1] = {count + 1};
    PyObject *values[] = {
        array_from(out->data, out->rows, 1, row, 0),
        array_from(out->data, out->rows, ny, row, 1),
        array_from(out->data, out->rows, n, row, 1 + ny),
        array_from(out->data, out->rows, n, row, 1 + ny + n),
        PyArray_SimpleNew(1, odims, NPY_INTP),
        outcome_status(b, count),
        outcome_joint(b, count),
        outcome_stiff(b, count),
        outcome_t_stop(b, count),
        outcome_value(b, count),
        outcome_bound(b, count),
        outcome_h_last(b, count),
        outcome_hlamb(b, count),
        outcome_steps(b, count),
        outcome_rejected(b, count),
        outcome_nfev(b, count),
        outcome_switches(b, count),
        outcome_messages(b, count),
        outcome_rows(b, count, offsetof(batch_outcome, tool_end), 3),
        outcome_rows(b, count, offsetof(batch_outcome, energy_start), 2),
        outcome_rows(b, count, offsetof(batch_outcome, energy_end), 2),
    };
    const int FIELDS = (int)(sizeof values / sizeof values[0]);
    _Static_assert(sizeof values / sizeof values[0] == sizeof names / sizeof names[0],
                   "a name for every value");
    PyObject *result = PyDict_New();
    int ok = result != NULL;
    for (int f = 0; f < FIELDS; f++)
        ok = ok && values[f] != NULL;
    if (ok)
        memcpy(PyArray_DATA((PyArrayObject *)values[4]), offsets,
               (size_t)(count + 1) * sizeof(npy_intp));
    for (int f = 0; ok && f < FIELDS; f++)
        ok = PyDict_SetItemString(result, names[f], values[f]) == 0;
    for (int f = 0; f < FIELDS; f++)
        Py_XDECREF(values[f]);
    if (!ok) {
        Py_XDECREF(result);
        return NULL;
    }
    return result;
}

/* Run k of a batch into out (its rows appended) and b; -1 where memory runs out. Called
 * without the GIL: the forces are constants or compiled. */
static int batch_run(const robomodel_kernels *k, forces_t *F, const limits_t *L0,
                     const run_spec *S, output_t *out, batch_outcome *b, npy_intp first_row)
{
    const int n = F->n;
    limits_t L = *L0;
    run_result R;
    if (integrate_run(S, F, &L, out, &R))
        return -1;
    const double *first = out->data + first_row * out->row + 1;
    const double *last = out->data + (out->rows - 1) * out->row + 1;
    const double *in[2] = {first, first + n};
    c_energy(k, in, b->energy_start);
    in[0] = last;
    in[1] = last + n;
    c_energy(k, in, b->energy_end);
    k->tool(last, b->tool_end);
    b->status = R.status;
    b->joint = L.joint;
    b->stiff = R.stiff;
    b->t_stop = R.t_stop;
    b->value = L.value;
    b->bound = L.bound;
    b->h_last = R.h_last;
    b->hlamb = R.hlamb;
    b->steps = R.steps;
    b->rejected = R.rejected;
    b->nfev = F->nfev;
    b->switches = R.switches;
    memcpy(b->message, F->message, sizeof b->message);
    return 0;
}

/* Many runs in one call: point k starts from y0[k] with the run-time parameters
 * params[k] and the forces forces[k] (constant) or the compiled force function, each with
 * its own step control; the same code as integrate(), so each run's result is the one
 * integrate() gives it alone. The GIL is released for the whole batch. */
static PyObject *py_integrate_batch(KernelsObject *self, PyObject *args, PyObject *kwargs)
{
    const robomodel_kernels *k = self->k;
    const int n = self->ndof, ny = self->ny, np = self->nparam;
    run_options o;
    if (parse_options("integrate_batch", args, kwargs, &o) < 0)
        return NULL;
    if (o.progress != Py_None || o.progress_steps != 0) {
        PyErr_SetString(PyExc_TypeError,
                        "integrate_batch() has no progress option (it runs without the GIL)");
        return NULL;
    }
    if (o.force_kind != FORCE_CONSTANT && o.force_kind != FORCE_C) {
        PyErr_SetString(PyExc_ValueError,
                        "integrate_batch: the forces must be constants or compiled (no Python)");
        return NULL;
    }
    PyArrayObject *keep[9] = {NULL};
    output_t out = output_new(n, ny);
    PyObject *result = NULL;
    npy_intp *offsets = NULL;
    batch_outcome *outcomes = NULL;
    double *saved = NULL;
    void *block = NULL;
    forces_t F0;
    if (forces_init(&F0, k, ny, &block) < 0)
        return PyErr_NoMemory();
    keep[0] = as_matrix(o.y0, -1, ny, "y0");
    if (keep[0] == NULL)
        goto cleanup;
    npy_intp count = PyArray_DIM(keep[0], 0);
    const double *y0 = PyArray_DATA(keep[0]);
    npy_intp n_eval = 0;
    const double *t_eval = times_from(o.t_eval, &keep[1], &n_eval);
    if (t_eval == NULL)
        goto cleanup;
    limits_t L0;
    if (limits_from(n, ny, o.lower, o.upper, o.velocity, o.force_limit, &keep[2], &L0))
        goto cleanup;
    const double *constant = NULL;
    force_fn cfun = NULL;
    if (o.force_kind == FORCE_CONSTANT) {
        keep[6] = as_matrix(o.force, count, n, "force");
        if (keep[6] == NULL)
            goto cleanup;
        constant = PyArray_DATA(keep[6]);
    } else {
        cfun = (force_fn)PyCapsule_GetPointer(o.force, "robomodel.force");
        if (cfun == NULL)
            goto cleanup;
    }
    if (coulomb_from(self, &o, &keep[7], &F0) < 0)
        goto cleanup;
    const double *params = NULL;
    if (o.params != Py_None) {
        keep[8] = as_matrix(o.params, count, np, "params");
        if (keep[8] == NULL)
            goto cleanup;
        params = PyArray_DATA(keep[8]);
    }
    offsets = calloc((size_t)count + 1, sizeof *offsets);
    outcomes = calloc((size_t)count + 1, sizeof *outcomes);
    saved = calloc((size_t)np + 1, sizeof *saved);
    if (offsets == NULL || outcomes == NULL || saved == NULL) {
        PyErr_NoMemory();
        goto cleanup;
    }
    int failed = 0;
    use_values(self);
    k->get_parameters(saved);
    Py_BEGIN_ALLOW_THREADS
    for (npy_intp r = 0; r < count && !failed; r++) {
        if (params != NULL)
            k->set_parameters(params + r * np);
        forces_t F = F0; /* the same scratch, reset: each run starts as integrate()'s */
        memset(F.held, 0, (size_t)n * sizeof(double));
        memset(F.slip, 0, (size_t)n * sizeof(int));
        F.mode = o.force_kind;
        F.constant = constant != NULL ? constant + r * n : NULL;
        F.cfun = cfun;
        run_spec S = {y0 + r * ny, t_eval, n_eval, o.t_end, o.rtol, o.atol, o.max_step,
                      o.first_step, o.dt, o.every, 0, o.max_steps, o.max_samples, NULL};
        failed = batch_run(k, &F, &L0, &S, &out, &outcomes[r], offsets[r]) < 0;
        offsets[r + 1] = out.rows;
    }
    Py_END_ALLOW_THREADS
    k->set_parameters(saved);
    if (failed)
        PyErr_NoMemory();
    else
        result = batch_result(&out, offsets, outcomes, count);
cleanup:
    free(out.data);
    free(offsets);
    free(outcomes);
    free(saved);
    free(block);
    for (int i = 0; i < 9; i++)
        Py_XDECREF(keep[i]);
    return result;
}
