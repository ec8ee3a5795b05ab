/* robomodel compiled model: the generated kernels of one robot, their Python bindings, and
 * the DOP853 / RK4 integrator of its equations of motion.
 *
 * This file is a template: robomodel.compiled.codegen fills in the markers `@NAME@` (a module
 * name, the number of joints, the generated kernels, the DOP853 coefficients taken from scipy
 * and the integrator's enums from robomodel.compiled.integrator) and
 * robomodel.compiled.kernel_cache compiles the result. Arrays are row-major doubles in SI units.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NDOF @NDOF@

/* Two doubles in one vector register (SSE2 on x86-64, NEON on arm64): the batch kernel
 * k_forward_pair computes two states per instruction, lane by lane, so that its results are
 * the scalar kernel's exactly. Trigonometric functions go lane by lane. */
typedef double pair_t __attribute__((vector_size(2 * sizeof(double))));
static inline pair_t pair_cos(pair_t x) { return (pair_t){cos(x[0]), cos(x[1])}; }
static inline pair_t pair_sin(pair_t x) { return (pair_t){sin(x[0]), sin(x[1])}; }
static inline pair_t pair_sign(pair_t x)
{
    return (pair_t){(double)((x[0] > 0.0) - (x[0] < 0.0)), (double)((x[1] > 0.0) - (x[1] < 0.0))};
}

/* ---- run-time parameters ------------------------------------------------------------ */
/* A model compiled with some of its robot's parameters left symbolic reads them here (the
 * kernels' `param[k]`): one build serves every value. One copy per thread, so that batches
 * run in threads at once do not share them. */
#define NPARAM @NPARAM@
#if NPARAM > 0
static __thread double param[NPARAM];
#endif

/* ---- generated kernels ------------------------------------------------------------- */
#define ROBOMODEL_NOINLINE __attribute__((noinline))
@KERNELS@

#ifdef ROBOMODEL_FRICTION
/* q, q', the work of the drives W = integral of q'.Q dt, and the work of friction
 * W_f = integral of q'.F(q') dt: the energy balance is W - W_f = E(t) - E(0). */
#define NY (2 * NDOF + 2)
#else
#define NY (2 * NDOF + 1) /* q, q', and the work of the drives W = integral of q'.Q dt */
#endif

/* ---- DOP853 coefficients (scipy.integrate._ivp.dop853_coefficients) ---------------- */
@COEFFICIENTS@

/* ---- composite kernels --------------------------------------------------------------- */

#ifndef ROBOMODEL_ABA
@CHOLESKY@
#endif

/* q'' = M^-1 (tau - h); 1 where M is not positive definite. */
static int forward_dynamics(const double *q, const double *qd, const double *tau, double *qdd)
{
#ifdef ROBOMODEL_ABA
    /* The articulated-body algorithm, generated where it is fewer operations. */
    return k_forward(q, qd, tau, qdd);
#else
    /* M and h by separate kernels: one fused kernel compiles to much slower code. */
    double M[NDOF * NDOF], h[NDOF];
    k_mass(q, M);
    k_bias(q, qd, h);
    for (int i = 0; i < NDOF; i++)
        qdd[i] = tau[i] - h[i];
    return cholesky_solve(M, qdd);
#endif
}

typedef int (*kernel_fn)(const double *const *in, double *out);
/* Two states at once: bit 0 or bit 1 set where the first or the second fails. */
typedef int (*pair_fn)(const double *const *a, const double *const *b, double *out_a,
                       double *out_b);

static int w_mass(const double *const *in, double *out) { k_mass(in[0], out); return 0; }
static int w_coriolis(const double *const *in, double *out) { k_coriolis(in[0], in[1], out); return 0; }
static int w_gravity(const double *const *in, double *out) { k_gravity(in[0], out); return 0; }
static int w_bias(const double *const *in, double *out) { k_bias(in[0], in[1], out); return 0; }
static int w_tool(const double *const *in, double *out) { k_tool(in[0], out); return 0; }
static int w_jacobian(const double *const *in, double *out) { k_jacobian(in[0], out); return 0; }
static int w_frames(const double *const *in, double *out) { k_frames(in[0], out); return 0; }

static int w_forward(const double *const *in, double *out)
{
    return forward_dynamics(in[0], in[1], in[2], out);
}

#ifdef ROBOMODEL_ABA
static int w_forward_pair(const double *const *a, const double *const *b, double *out_a,
                          double *out_b)
{
    return k_forward_pair(a[0], a[1], a[2], out_a, b[0], b[1], b[2], out_b);
}
#define FORWARD_PAIR w_forward_pair
#else
#define FORWARD_PAIR NULL
#endif

static int w_inverse(const double *const *in, double *out)
{
    k_inverse(in[0], in[1], in[2], out);
    return 0;
}

static int w_energy(const double *const *in, double *out)
{
    double M[NDOF * NDOF], t = 0.0;
    k_mass(in[0], M);
    for (int i = 0; i < NDOF; i++) {
        double s = 0.0;
        for (int j = 0; j < NDOF; j++)
            s += M[i * NDOF + j] * in[1][j];
        t += in[1][i] * s;
    }
    out[0] = 0.5 * t;
    k_potential(in[0], out + 1);
    return 0;
}

/* ---- bindings ------------------------------------------------------------------------ */

typedef struct {
    kernel_fn fn;
    pair_fn pair; /* for batches, where there is one (NULL: state by state) */
    int nin;
    const char *args[3];
    int out_nd;
    npy_intp out_dims[3];
    const char *failure;
} kernel_spec;

static const kernel_spec SPECS[] = {
    {w_mass, NULL, 1, {"q"}, 2, {NDOF, NDOF}, NULL},
    {w_coriolis, NULL, 2, {"q", "qd"}, 2, {NDOF, NDOF}, NULL},
    {w_gravity, NULL, 1, {"q"}, 1, {NDOF}, NULL},
    {w_bias, NULL, 2, {"q", "qd"}, 1, {NDOF}, NULL},
    {w_forward, FORWARD_PAIR, 3, {"q", "qd", "tau"}, 1, {NDOF},
     "the mass matrix is not positive definite"},
    {w_inverse, NULL, 3, {"q", "qd", "qdd"}, 1, {NDOF}, NULL},
    {w_tool, NULL, 1, {"q"}, 1, {3}, NULL},
    {w_jacobian, NULL, 1, {"q"}, 2, {6, NDOF}, NULL},
    {w_frames, NULL, 1, {"q"}, 3, {NDOF, 4, 4}, NULL},
    {w_energy, NULL, 2, {"q", "qd"}, 1, {2}, NULL},
};

static const char *const NAMES[] = {
    "mass_matrix", "coriolis_matrix", "gravity", "bias", "forward_dynamics",
    "inverse_dynamics", "tool", "jacobian", "frames", "energy",
};

/* Call one kernel on one state (arrays of n) or a batch (arrays N x n). */
static PyObject *call_kernel(int which, PyObject *const *args, Py_ssize_t nargs)
{
    const kernel_spec *s = &SPECS[which];
    const char *name = NAMES[which];
    PyArrayObject *arr[3] = {NULL, NULL, NULL};
    const double *ptr[3];
    PyArrayObject *out = NULL;
    npy_intp batch = -1; /* -1: one state */
    if (nargs != s->nin) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d arguments, got %zd", name, s->nin, nargs);
        return NULL;
    }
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
                PyErr_Format(PyExc_ValueError, "%s: %s must be an array of real numbers", name,
                             s->args[k]);
                goto fail;
            }
        }
        int nd = PyArray_NDIM(arr[k]);
        npy_intp *dims = PyArray_DIMS(arr[k]);
        npy_intp len = nd == 1 ? dims[0] : nd == 2 ? dims[1] : -1;
        npy_intp b = nd == 2 ? dims[0] : -1;
        if (len != NDOF) {
            if (nd == 1 || nd == 2)
                PyErr_Format(PyExc_ValueError, "%s: %s must have %d entries per state, got %zd",
                             name, s->args[k], NDOF, (Py_ssize_t)len);
            else
                PyErr_Format(PyExc_ValueError,
                             "%s: %s must be one state (%d,) or a batch (N, %d), got %d dimensions",
                             name, s->args[k], NDOF, NDOF, nd);
            goto fail;
        }
        if (k == 0)
            batch = b;
        else if (b != batch) {
            PyErr_Format(PyExc_ValueError, "%s: %s and %s must hold the same number of states",
                         name, s->args[0], s->args[k]);
            goto fail;
        }
        ptr[k] = (const double *)PyArray_DATA(arr[k]);
    }
    {
        npy_intp dims[4];
        int nd = s->out_nd;
        npy_intp count = batch < 0 ? 1 : batch, size = 1;
        for (int d = 0; d < nd; d++)
            size *= s->out_dims[d];
        if (batch < 0) {
            memcpy(dims, s->out_dims, nd * sizeof(npy_intp));
        } else {
            dims[0] = batch;
            memcpy(dims + 1, s->out_dims, nd * sizeof(npy_intp));
            nd += 1;
        }
        out = (PyArrayObject *)PyArray_SimpleNew(nd, dims, NPY_DOUBLE);
        if (out == NULL)
            goto fail;
        double *o = (double *)PyArray_DATA(out);
        npy_intp bad = -1, i = 0;
        if (s->pair != NULL) {
            for (; i + 1 < count; i += 2) {
                const double *a[3], *b[3];
                for (int k = 0; k < s->nin; k++) {
                    a[k] = ptr[k] + i * NDOF;
                    b[k] = ptr[k] + (i + 1) * NDOF;
                }
                int failed = s->pair(a, b, o + i * size, o + (i + 1) * size);
                if (failed && bad < 0)
                    bad = failed & 1 ? i : i + 1;
            }
        }
        for (; i < count; i++) {
            const double *in[3] = {ptr[0] + i * NDOF, s->nin > 1 ? ptr[1] + i * NDOF : NULL,
                                   s->nin > 2 ? ptr[2] + i * NDOF : NULL};
            if (s->fn(in, o + i * size) && bad < 0)
                bad = i;
        }
        if (bad >= 0) {
            if (batch < 0)
                PyErr_Format(PyExc_ValueError, "%s: %s at this state", name, s->failure);
            else
                PyErr_Format(PyExc_ValueError, "%s: %s at state %zd", name, s->failure,
                             (Py_ssize_t)bad);
            goto fail;
        }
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

#define BINDING(i, fname)                                                                  \
    static PyObject *py_##fname(PyObject *self, PyObject *const *args, Py_ssize_t nargs)   \
    {                                                                                      \
        (void)self;                                                                        \
        return call_kernel(i, args, nargs);                                                \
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

/* ---- integrator -------------------------------------------------------------------- */

typedef void (*force_fn)(double t, const double *q, const double *qd, double *Q);

/* Statuses (STATUS_*) and force kinds (FORCE_*), from robomodel.compiled.integrator. */
@INTEGRATOR_ENUMS@

typedef struct {
    int mode;
    const double *constant;
    force_fn cfun;
    PyObject *callable;
    int hold;            /* zero-order hold: use `held` instead of evaluating */
    double held[NDOF];
    int status;          /* first failure seen in a right-hand side */
    Py_ssize_t nfev;
    char message[512];
    /* Stick and slip of Coulomb friction (adaptive steps only, see mode_dynamics): each
     * joint with coulomb[i] > 0 slips one way (slip[i] = +1 or -1, its friction
     * coulomb[i]*slip[i] over the whole step) or sticks (slip[i] = 0, q'_i = 0). */
    int modes;
    double coulomb[NDOF];
    int slip[NDOF];
} forces_t;

/* A force that is not a finite number stops the run (it would only shrink the step). */
static int check_force(forces_t *F, double t, const double *Q)
{
    for (int i = 0; i < NDOF; i++)
        if (!isfinite(Q[i])) {
            if (F->status == STATUS_COMPLETED) {
                snprintf(F->message, sizeof F->message, "Q%d = %g at t = %.9g s", i + 1, Q[i], t);
                F->status = STATUS_FORCE_ERROR;
            }
            return -1;
        }
    return 0;
}

static int evaluate_force(forces_t *F, double t, const double *y, double *Q)
{
    if (F->hold) {
        memcpy(Q, F->held, sizeof F->held);
        return 0;
    }
    if (F->mode == FORCE_CONSTANT) {
        memcpy(Q, F->constant, NDOF * sizeof(double));
        return 0;
    }
    if (F->mode == FORCE_C) {
        F->cfun(t, y, y + NDOF, Q);
        return check_force(F, t, Q);
    }
    npy_intp dims[1] = {NDOF};
    PyObject *q = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
    PyObject *qd = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
    PyObject *r = NULL, *a = NULL;
    if (q == NULL || qd == NULL)
        goto error;
    memcpy(PyArray_DATA((PyArrayObject *)q), y, NDOF * sizeof(double));
    memcpy(PyArray_DATA((PyArrayObject *)qd), y + NDOF, NDOF * sizeof(double));
#if NPARAM > 0
    /* the callback may evaluate another binding of this module's parameters */
    double saved[NPARAM];
    memcpy(saved, param, sizeof saved);
#endif
    r = PyObject_CallFunction(F->callable, "dOO", t, q, qd);
#if NPARAM > 0
    memcpy(param, saved, sizeof saved);
#endif
    if (r == NULL)
        goto error;
    a = PyArray_FROMANY(r, NPY_DOUBLE, 0, 1, NPY_ARRAY_IN_ARRAY);
    if (a == NULL)
        goto error;
    if (PyArray_SIZE((PyArrayObject *)a) != NDOF) {
        PyErr_Format(PyExc_ValueError, "the force function returned %zd values, expected %d",
                     (Py_ssize_t)PyArray_SIZE((PyArrayObject *)a), NDOF);
        goto error;
    }
    memcpy(Q, PyArray_DATA((PyArrayObject *)a), NDOF * sizeof(double));
    Py_DECREF(q);
    Py_DECREF(qd);
    Py_DECREF(r);
    Py_DECREF(a);
    return check_force(F, t, Q);
error:
    if (F->status == STATUS_COMPLETED) {
        PyObject *type, *value, *tb;
        PyErr_Fetch(&type, &value, &tb);
        PyErr_NormalizeException(&type, &value, &tb);
        PyObject *text = value ? PyObject_Str(value) : NULL;
        const char *tname = type ? ((PyTypeObject *)type)->tp_name : "error";
        const char *msg = text ? PyUnicode_AsUTF8(text) : NULL;
        snprintf(F->message, sizeof F->message, "%s: %s", tname, msg ? msg : "");
        Py_XDECREF(text);
        Py_XDECREF(type);
        Py_XDECREF(value);
        Py_XDECREF(tb);
        F->status = STATUS_FORCE_ERROR;
    }
    PyErr_Clear();
    Py_XDECREF(q);
    Py_XDECREF(qd);
    Py_XDECREF(r);
    Py_XDECREF(a);
    for (int i = 0; i < NDOF; i++)
        Q[i] = NAN;
    return -1;
}

/* Solve A x = b in place for an m x m positive definite A (row-major); 1 where it is not. */
static int cholesky_m(double *A, double *b, int m)
{
    for (int j = 0; j < m; j++) {
        double d = A[j * m + j];
        for (int k = 0; k < j; k++)
            d -= A[j * m + k] * A[j * m + k];
        if (!(d > 0.0))
            return 1;
        d = sqrt(d);
        A[j * m + j] = d;
        for (int i = j + 1; i < m; i++) {
            double s = A[i * m + j];
            for (int k = 0; k < j; k++)
                s -= A[i * m + k] * A[j * m + k];
            A[i * m + j] = s / d;
        }
    }
    for (int i = 0; i < m; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++)
            s -= A[i * m + k] * b[k];
        b[i] = s / A[i * m + i];
    }
    for (int i = m - 1; i >= 0; i--) {
        double s = b[i];
        for (int k = i + 1; k < m; k++)
            s -= A[k * m + i] * b[k];
        b[i] = s / A[i * m + i];
    }
    return 0;
}

static inline double sign_of(double x) { return (double)((x > 0.0) - (x < 0.0)); }

/* q'' in the joints' friction modes (Filippov's solution of the discontinuous equations):
 * a slipping joint's Coulomb friction is coulomb*slip over the whole step, a smooth force,
 * so that the step is not cut by the jump of sign(q') (the jump is located between steps
 * instead, see mode_event); a stuck joint keeps q'_i = q''_i = 0 while the friction it needs,
 * hold[i] = (Q - h - M q'')_i, stays within its Coulomb friction. 1 where M fails. */
static int mode_dynamics(const forces_t *F, const double *y, const double *Q, double *qdd,
                         double *hold)
{
    const double *qd = y + NDOF;
    double tau[NDOF];
    int stuck = 0;
    for (int i = 0; i < NDOF; i++) {
        /* the kernels apply coulomb*sign(q'): replace it by the mode's (0 = 0 where stuck) */
        tau[i] = Q[i] - F->coulomb[i] * ((double)F->slip[i] - sign_of(qd[i]));
        if (hold != NULL)
            hold[i] = 0.0;
        stuck += F->coulomb[i] > 0.0 && F->slip[i] == 0;
    }
    if (!stuck)
        return forward_dynamics(y, qd, tau, qdd);
    double M[NDOF * NDOF], h[NDOF], A[NDOF * NDOF], x[NDOF];
    int free_[NDOF], m = 0;
    k_mass(y, M);
    k_bias(y, qd, h);
    for (int i = 0; i < NDOF; i++)
        if (!(F->coulomb[i] > 0.0 && F->slip[i] == 0))
            free_[m++] = i;
    for (int r = 0; r < m; r++) {
        for (int c = 0; c < m; c++)
            A[r * m + c] = M[free_[r] * NDOF + free_[c]];
        x[r] = tau[free_[r]] - h[free_[r]];
    }
    if (m > 0 && cholesky_m(A, x, m))
        return 1;
    for (int i = 0; i < NDOF; i++)
        qdd[i] = 0.0;
    for (int r = 0; r < m; r++)
        qdd[free_[r]] = x[r];
    if (hold != NULL)
        for (int i = 0; i < NDOF; i++) {
            if (!(F->coulomb[i] > 0.0 && F->slip[i] == 0))
                continue;
            double s = tau[i] - h[i];
            for (int k = 0; k < NDOF; k++)
                s -= M[i * NDOF + k] * qdd[k];
            hold[i] = s;
        }
    return 0;
}

/* dy/dt for y = (q, q', W) or (q, q', W, W_f); Q receives the generalized forces used. */
static void rhs(forces_t *F, double t, const double *y, double *dy, double *Q)
{
    F->nfev++;
    if (evaluate_force(F, t, y, Q)) {
        for (int i = 0; i < NY; i++)
            dy[i] = NAN;
        return;
    }
    const double *qd = y + NDOF;
    memcpy(dy, qd, NDOF * sizeof(double));
    int failed = F->modes ? mode_dynamics(F, y, Q, dy + NDOF, NULL)
                          : forward_dynamics(y, qd, Q, dy + NDOF);
    if (failed) {
        /* A state that overflowed fails the factorization too: say which it was. */
        int finite = 1;
        for (int i = 0; i < 2 * NDOF; i++)
            finite &= isfinite(y[i]) != 0;
        if (F->status == STATUS_COMPLETED)
            F->status = finite ? STATUS_SINGULAR_MASS_MATRIX : STATUS_NON_FINITE_STATE;
        for (int i = NDOF; i < NY; i++)
            dy[i] = NAN;
        return;
    }
    double w = 0.0;
    for (int i = 0; i < NDOF; i++)
        w += qd[i] * Q[i];
    dy[2 * NDOF] = w;
#ifdef ROBOMODEL_FRICTION
    double fr[NDOF], wf = 0.0;
    k_friction(qd, fr);
    for (int i = 0; i < NDOF; i++) {
        if (F->modes) /* the Coulomb friction of the joint's mode */
            fr[i] += F->coulomb[i] * ((double)F->slip[i] - sign_of(qd[i]));
        wf += qd[i] * fr[i];
    }
    dy[2 * NDOF + 1] = wf;
#endif
}

/* Growable output: rows of t, y (NY), Q (NDOF), q'' (NDOF). */
typedef struct {
    double *data;
    npy_intp rows, capacity;
} output_t;

#define ROW (1 + NY + 2 * NDOF)

static int output_push(output_t *o, double t, const double *y, const double *Q,
                       const double *ydot)
{
    if (o->rows == o->capacity) {
        npy_intp cap = o->capacity ? 2 * o->capacity : 1024;
        double *d = realloc(o->data, (size_t)cap * ROW * sizeof(double));
        if (d == NULL)
            return -1;
        o->data = d;
        o->capacity = cap;
    }
    double *r = o->data + o->rows * ROW;
    r[0] = t;
    memcpy(r + 1, y, NY * sizeof(double));
    memcpy(r + 1 + NY, Q, NDOF * sizeof(double));
    memcpy(r + 1 + NY + NDOF, ydot + NDOF, NDOF * sizeof(double));
    o->rows++;
    return 0;
}

/* Record an output point: forces and accelerations are evaluated at the state itself. */
static int output_state(output_t *o, forces_t *F, double t, const double *y)
{
    double Q[NDOF], dy[NY];
    int status = F->status;
    rhs(F, t, y, dy, Q);
    F->nfev--; /* not an integration stage */
    F->status = status;
    return output_push(o, t, y, Q, dy);
}

typedef struct {
    const double *lower, *upper, *velocity, *force;
    int joint;
    double value, bound;
} limits_t;

static int check_state(limits_t *L, const double *y, const double *Q)
{
    for (int i = 0; i < NY; i++)
        if (!isfinite(y[i])) {
            L->joint = i < 2 * NDOF ? i % NDOF : -1;
            L->value = y[i];
            return STATUS_NON_FINITE_STATE;
        }
    for (int i = 0; i < NDOF; i++) {
        L->joint = i;
        if (y[i] < L->lower[i]) {
            L->value = y[i];
            L->bound = L->lower[i];
            return STATUS_LOWER_LIMIT;
        }
        if (y[i] > L->upper[i]) {
            L->value = y[i];
            L->bound = L->upper[i];
            return STATUS_UPPER_LIMIT;
        }
        if (fabs(y[NDOF + i]) > L->velocity[i]) {
            L->value = y[NDOF + i];
            L->bound = L->velocity[i];
            return STATUS_VELOCITY_LIMIT;
        }
        if (Q != NULL && fabs(Q[i]) > L->force[i]) {
            L->value = Q[i];
            L->bound = L->force[i];
            return STATUS_FORCE_LIMIT;
        }
    }
    L->joint = -1;
    return STATUS_COMPLETED;
}

static double rms_norm(const double *x, const double *scale)
{
    double s = 0.0;
    for (int i = 0; i < NY; i++)
        s += (x[i] / scale[i]) * (x[i] / scale[i]);
    return sqrt(s / NY);
}

static PyObject *array_from(const double *data, npy_intp rows, npy_intp cols, npy_intp stride,
                            npy_intp offset)
{
    npy_intp dims[2] = {rows, cols};
    PyObject *a = PyArray_SimpleNew(cols == 1 ? 1 : 2, dims, NPY_DOUBLE);
    if (a == NULL)
        return NULL;
    double *d = PyArray_DATA((PyArrayObject *)a);
    for (npy_intp r = 0; r < rows; r++)
        memcpy(d + r * cols, data + r * stride + offset, cols * sizeof(double));
    return a;
}

static const double *as_vector(PyObject *obj, PyArrayObject **keep, npy_intp len,
                               const char *what)
{
    *keep = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 1, 1, NPY_ARRAY_IN_ARRAY);
    if (*keep == NULL)
        return NULL;
    if (PyArray_SIZE(*keep) != len) {
        PyErr_Format(PyExc_ValueError, "%s must have %zd entries", what, (Py_ssize_t)len);
        return NULL;
    }
    return PyArray_DATA(*keep);
}

/* Set this thread's run-time parameters from a vector of NPARAM numbers; -1 with an
 * exception where it is not one. */
static int set_parameters_from(PyObject *obj)
{
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 1, 1,
                                                        NPY_ARRAY_IN_ARRAY);
    if (a == NULL)
        return -1;
    if (PyArray_SIZE(a) != NPARAM) {
        PyErr_Format(PyExc_ValueError, "params must have %d entries, got %zd", NPARAM,
                     (Py_ssize_t)PyArray_SIZE(a));
        Py_DECREF(a);
        return -1;
    }
#if NPARAM > 0
    memcpy(param, PyArray_DATA(a), sizeof param);
#endif
    Py_DECREF(a);
    return 0;
}

static PyObject *py_set_parameters(PyObject *self, PyObject *obj)
{
    (void)self;
    if (set_parameters_from(obj) < 0)
        return NULL;
    Py_RETURN_NONE;
}

static PyObject *py_get_parameters(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    npy_intp dims[1] = {NPARAM};
    PyObject *a = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
#if NPARAM > 0
    if (a != NULL)
        memcpy(PyArray_DATA((PyArrayObject *)a), param, sizeof param);
#endif
    return a;
}

/* The integrator's stops from the four vectors of n (NULL with an exception where one is
 * not); keep[0..3] own the arrays. */
static int limits_from(PyObject *lo, PyObject *up, PyObject *ve, PyObject *fl,
                       PyArrayObject **keep, limits_t *L)
{
    memset(L, 0, sizeof *L);
    L->lower = as_vector(lo, &keep[0], NDOF, "lower");
    L->upper = L->lower ? as_vector(up, &keep[1], NDOF, "upper") : NULL;
    L->velocity = L->upper ? as_vector(ve, &keep[2], NDOF, "velocity") : NULL;
    L->force = L->velocity ? as_vector(fl, &keep[3], NDOF, "force_limit") : NULL;
    return L->force == NULL ? -1 : 0;
}

/* The output times: keep owns the array; NULL with an exception where they are not. */
static const double *times_from(PyObject *obj, PyArrayObject **keep, npy_intp *count)
{
    *keep = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, 1, 1, NPY_ARRAY_IN_ARRAY);
    if (*keep == NULL)
        return NULL;
    *count = PyArray_SIZE(*keep);
    return PyArray_DATA(*keep);
}

/* The coefficients of DOP853's dense output over a step of size h from (t, y). */
static void dense_prepare(forces_t *F, double t, double h, const double *y, const double *ynew,
                          double K[16][NY], double Fd[7][NY])
{
    double ytmp[NY], Q[NDOF];
    int status = F->status;
    for (int s = N_STAGES + 1; s < N_STAGES_EXTENDED; s++) {
        for (int i = 0; i < NY; i++) {
            double acc = 0.0;
            for (int j = 0; j < s; j++) acc += DOP_A[s][j] * K[j][i];
            ytmp[i] = y[i] + h * acc;
        }
        rhs(F, t + DOP_C[s] * h, ytmp, K[s], Q);
    }
    F->status = status;
    for (int i = 0; i < NY; i++) {
        double dyv = ynew[i] - y[i];
        Fd[0][i] = dyv;
        Fd[1][i] = h * K[0][i] - dyv;
        Fd[2][i] = 2.0 * dyv - h * (K[N_STAGES][i] + K[0][i]);
        for (int r = 0; r < 4; r++) {
            double acc = 0.0;
            for (int j = 0; j < N_STAGES_EXTENDED; j++) acc += DOP_D[r][j] * K[j][i];
            Fd[3 + r][i] = h * acc;
        }
    }
}

/* The state at the fraction x of the step (as scipy's Dop853DenseOutput). */
static void dense_eval(double Fd[7][NY], const double *y, double x, double *yi)
{
    for (int i = 0; i < NY; i++) {
        double v = 0.0;
        for (int r = 6; r >= 0; r--) {
            v += Fd[r][i];
            v *= ((6 - r) % 2 == 0) ? x : 1.0 - x;
        }
        yi[i] = y[i] + v;
    }
}

/* A change of friction mode due at the state y (forces Q): a slipping joint whose velocity
 * turned against its mode (it came to rest within the step), or a stuck one that needs more
 * than its Coulomb friction to stay. */
static int mode_event(const forces_t *F, const double *y, const double *Q)
{
    if (!F->modes)
        return 0;
    int stuck = 0;
    for (int i = 0; i < NDOF; i++) {
        if (!(F->coulomb[i] > 0.0))
            continue;
        if (F->slip[i] != 0 && (double)F->slip[i] * y[NDOF + i] < 0.0)
            return 1;
        stuck += F->slip[i] == 0;
    }
    double qdd[NDOF], hold[NDOF];
    if (!stuck || mode_dynamics(F, y, Q, qdd, hold)) /* M fails: the integrator says so */
        return 0;
    for (int i = 0; i < NDOF; i++)
        if (F->coulomb[i] > 0.0 && F->slip[i] == 0 && fabs(hold[i]) > F->coulomb[i])
            return 1;
    return 0;
}

/* The modes at (t, y): a slipping joint that came to rest sticks there (q'_i = 0 exactly);
 * then, while a stuck joint needs more than its Coulomb friction, the one that needs the
 * most beyond it slips the way it is pushed (the sign of the friction it would need). */
static void switch_modes(forces_t *F, double t, double *y)
{
    double Q[NDOF], qdd[NDOF], hold[NDOF];
    int status = F->status;
    for (int i = 0; i < NDOF; i++)
        if (F->coulomb[i] > 0.0 && (double)F->slip[i] * y[NDOF + i] <= 0.0) {
            y[NDOF + i] = 0.0;
            F->slip[i] = 0;
        }
    for (int pass = 0; pass < NDOF; pass++) {
        evaluate_force(F, t, y, Q);
        if (F->status != status || mode_dynamics(F, y, Q, qdd, hold))
            break; /* the next right-hand side reports it */
        int worst = -1;
        double excess = 0.0;
        for (int i = 0; i < NDOF; i++)
            if (F->coulomb[i] > 0.0 && F->slip[i] == 0 &&
                fabs(hold[i]) - F->coulomb[i] > excess) {
                excess = fabs(hold[i]) - F->coulomb[i];
                worst = i;
            }
        if (worst < 0)
            break;
        F->slip[worst] = hold[worst] > 0.0 ? 1 : -1;
    }
    F->status = status;
}

static int violates(forces_t *F, limits_t *L, double t, double h, const double *y,
                    double Fd[7][NY], double x)
{
    double yi[NY], Q[NDOF];
    int status = F->status;
    dense_eval(Fd, y, x, yi);
    evaluate_force(F, t + x * h, yi, Q);
    F->status = status;
    return check_state(L, yi, Q) != STATUS_COMPLETED || mode_event(F, yi, Q);
}

/* Every so many steps: honour Ctrl-C and tell the progress callback (if any) the time. */
static int report_progress(PyObject *progress, double t)
{
    if (PyErr_CheckSignals()) {
        PyErr_Clear();
        return STATUS_INTERRUPTED;
    }
    if (progress == Py_None)
        return STATUS_COMPLETED;
    PyObject *r = PyObject_CallFunction(progress, "d", t);
    if (r == NULL) {
        int status = PyErr_ExceptionMatches(PyExc_KeyboardInterrupt) ? STATUS_INTERRUPTED
                                                                        : STATUS_PROGRESS_ERROR;
        PyErr_Clear();
        return status;
    }
    Py_DECREF(r);
    return STATUS_COMPLETED;
}

/* What one run is asked to do (see py_integrate for the meaning of each field). */
typedef struct {
    const double *y0, *t_eval;
    npy_intp n_eval;
    double t_end, rtol, atol, max_step, first_step, dt;
    int every, progress_steps;
    Py_ssize_t max_steps, max_samples;
    PyObject *progress; /* called with the GIL held; unused where progress_steps is 0 */
} run_spec;

/* How it ended. */
typedef struct {
    int status, stiff, every;
    double t_stop, h_last, hlamb;
    npy_intp steps, rejected, switches;
} run_result;

/* One integration from S->y0 over S->t_eval into out: the Python API is used only for a
 * Python force (F->mode FORCE_PYTHON) and the progress callback, so a run with neither
 * needs no GIL. -1 where memory runs out. */
static int integrate_run(const run_spec *S, forces_t *F, limits_t *L, output_t *out,
                         run_result *R)
{
    const double *y0 = S->y0, *t_eval = S->t_eval;
    npy_intp n_eval = S->n_eval;
    double t_end = S->t_end, rtol = S->rtol, atol = S->atol, max_step = S->max_step;
    double first_step = S->first_step, dt = S->dt;
    int every = S->every, progress_steps = S->progress_steps;
    Py_ssize_t max_steps = S->max_steps, max_samples = S->max_samples;
    PyObject *progress = S->progress;
    npy_intp switches = 0; /* changes of friction mode */

    double t = t_eval[0], y[NY], f[NY], Q[NDOF], Qnew[NDOF];
    double K[16][NY], ytmp[NY], ynew[NY], scale[NY], e3[NY], e5[NY], ysti[NY];
    double Fd[7][NY];
    npy_intp next = 0, steps = 0, rejected = 0;
    int status = STATUS_COMPLETED;
    double t_stop = t;
    /* What the adaptive steps were doing when the run ended: the last accepted step, and
     * Hairer's stiffness test of DOP853 (h |lambda| estimated from the last two stages at
     * t + h; above 6.1 in 15 tests, none 6 times in a row below: the step is held at the
     * method's stability limit, not by its accuracy). */
    double h_last = 0.0, hlamb = 0.0;
    int iasti = 0, nonsti = 0, stiff = 0;
    memcpy(y, y0, sizeof y);
    if (F->modes) { /* each joint slips the way it moves; one at rest sticks if it can */
        for (int i = 0; i < NDOF; i++)
            F->slip[i] = (int)sign_of(y[NDOF + i]);
        switch_modes(F, t, y);
    }

    rhs(F, t, y, f, Q);
    status = F->status ? F->status : check_state(L, y, Q);
    if (output_push(out, t, y, Q, f))
        return -1;
    next = 1;
    if (status != STATUS_COMPLETED)
        goto finished;

    if (dt > 0.0) {
        /* Classical RK4 with the forces held over each step (a sampled controller). */
        double total_d = ceil((t_end - t) / dt - 1e-9);
        npy_intp k = 0, total = total_d < 9e18 ? (npy_intp)total_d : (npy_intp)9e18;
        double t0 = t;
        /* keep at most max_samples rows: 1 + ceil(kept / every) of the steps it will take */
        npy_intp kept = max_steps > 0 && max_steps < total ? max_steps : total;
        if (max_samples > 1 && (kept + every - 1) / every > max_samples - 1)
            every = (int)fmin((double)((kept + max_samples - 2) / (max_samples - 1)),
                              2147483647.0);
        while (k < total) {
            if (max_steps > 0 && steps >= max_steps) {
                status = STATUS_STEP_BUDGET;
                goto finished;
            }
            double tn = k + 1 == total ? t_end : t0 + (k + 1) * dt, hstep = tn - t;
            double k2[NY], k3[NY], k4[NY], Qs[NDOF], yprev[NY], tprev = t;
            memcpy(yprev, y, sizeof y);
            memcpy(F->held, Q, sizeof Q);
            F->hold = 1;
            for (int i = 0; i < NY; i++) ytmp[i] = y[i] + 0.5 * hstep * f[i];
            rhs(F, t + 0.5 * hstep, ytmp, k2, Qs);
            for (int i = 0; i < NY; i++) ytmp[i] = y[i] + 0.5 * hstep * k2[i];
            rhs(F, t + 0.5 * hstep, ytmp, k3, Qs);
            for (int i = 0; i < NY; i++) ytmp[i] = y[i] + hstep * k3[i];
            rhs(F, tn, ytmp, k4, Qs);
            for (int i = 0; i < NY; i++)
                y[i] += hstep / 6.0 * (f[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            F->hold = 0;
            t = tn;
            h_last = hstep;
            k++;
            steps++;
            rhs(F, t, y, f, Q);
            status = F->status ? F->status : check_state(L, y, Q);
            if (status != STATUS_COMPLETED) {
                int finite = 1;
                for (int i = 0; i < NY; i++)
                    finite &= isfinite(y[i]) != 0;
                if (!finite) { /* the history ends at the last finite state (kept below) */
                    t = tprev;
                    memcpy(y, yprev, sizeof y);
                    goto finished;
                }
            }
            if ((every <= 1 || k % every == 0 || k == total || status != STATUS_COMPLETED) &&
                output_push(out, t, y, Q, f))
                return -1;
            if (status != STATUS_COMPLETED)
                goto finished;
            if (progress_steps > 0 && steps % progress_steps == 0 &&
                (status = report_progress(progress, t)) != STATUS_COMPLETED)
                goto finished;
        }
        goto finished;
    }

    /* Adaptive DOP853, step control as in scipy.integrate.DOP853. */
    double h_abs;
    for (int i = 0; i < NY; i++)
        scale[i] = atol + fabs(y[i]) * rtol;
    if (first_step > 0.0) {
        h_abs = first_step;
    } else {
        double d0 = rms_norm(y, scale), d1 = rms_norm(f, scale), h0, h1, d2;
        double span = fabs(t_end - t);
        h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
        if (h0 > span) h0 = span;
        for (int i = 0; i < NY; i++) ytmp[i] = y[i] + h0 * f[i];
        rhs(F, t + h0, ytmp, K[1], Qnew);
        for (int i = 0; i < NY; i++) e5[i] = K[1][i] - f[i];
        d2 = rms_norm(e5, scale) / h0;
        double dm = d1 > d2 ? d1 : d2;
        h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? fmax(1e-6, h0 * 1e-3) : pow(0.01 / dm, 1.0 / 8.0);
        h_abs = fmin(fmin(100 * h0, h1), fmin(span, max_step));
        /* a failure in this trial step is found again by the real steps */
        F->status = STATUS_COMPLETED;
    }
    while (t < t_end) {
        double min_step = 10.0 * fabs(nextafter(t, INFINITY) - t);
        if (h_abs > max_step) h_abs = max_step;
        if (h_abs < min_step) h_abs = min_step;
        int accepted = 0, was_rejected = 0, pending = STATUS_COMPLETED;
        double t_new = t, h = 0.0;
        while (!accepted) {
            if (max_steps > 0 && steps + rejected >= max_steps) {
                status = STATUS_STEP_BUDGET;
                goto finished;
            }
            if (h_abs < min_step) {
                status = pending != STATUS_COMPLETED ? pending : STATUS_STEP_SIZE_TOO_SMALL;
                goto finished;
            }
            t_new = t + h_abs;
            if (t_new > t_end) t_new = t_end;
            h = t_new - t;
            h_abs = fabs(h);
            memcpy(K[0], f, sizeof f);
            for (int s = 1; s < N_STAGES; s++) {
                for (int i = 0; i < NY; i++) {
                    double acc = 0.0;
                    for (int j = 0; j < s; j++) acc += DOP_A[s][j] * K[j][i];
                    ytmp[i] = y[i] + h * acc;
                }
                rhs(F, t + DOP_C[s] * h, ytmp, K[s], Qnew);
                if (s == N_STAGES - 1) /* the last stage, at t + h: for the stiffness test */
                    memcpy(ysti, ytmp, sizeof ysti);
            }
            for (int i = 0; i < NY; i++) {
                double acc = 0.0;
                for (int j = 0; j < N_STAGES; j++) acc += DOP_B[j] * K[j][i];
                ynew[i] = y[i] + h * acc;
            }
            rhs(F, t_new, ynew, K[N_STAGES], Qnew);
            double n5 = 0.0, n3 = 0.0;
            for (int i = 0; i < NY; i++) {
                double a5 = 0.0, a3 = 0.0;
                for (int j = 0; j <= N_STAGES; j++) {
                    a5 += DOP_E5[j] * K[j][i];
                    a3 += DOP_E3[j] * K[j][i];
                }
                scale[i] = atol + fmax(fabs(y[i]), fabs(ynew[i])) * rtol;
                e5[i] = a5 / scale[i];
                e3[i] = a3 / scale[i];
                n5 += e5[i] * e5[i];
                n3 += e3[i] * e3[i];
            }
            double err = (n5 == 0.0 && n3 == 0.0) ? 0.0
                         : fabs(h) * n5 / sqrt((n5 + 0.01 * n3) * NY);
            if (!isfinite(err) || F->status != STATUS_COMPLETED) {
                /* A failed stage (singular M, a force that cannot be evaluated): shrink the
                 * step and retry, which brings the run up to the failure; the step size
                 * then runs out above and the failure is reported. */
                if (F->status != STATUS_COMPLETED)
                    pending = F->status;
                F->status = STATUS_COMPLETED;
                h_abs *= 0.2;
                was_rejected = 1;
                rejected++;
                continue;
            }
            if (err < 1.0) {
                double factor = err == 0.0 ? 10.0 : fmin(10.0, 0.9 * pow(err, -1.0 / 8.0));
                if (was_rejected && factor > 1.0) factor = 1.0;
                h_abs *= factor;
                accepted = 1;
            } else {
                h_abs *= fmax(0.2, 0.9 * pow(err, -1.0 / 8.0));
                was_rejected = 1;
                rejected++;
            }
        }
        steps++;
        h_last = fabs(h);
        {
            double num = 0.0, den = 0.0;
            for (int i = 0; i < 2 * NDOF; i++) {
                double d = K[N_STAGES][i] - K[N_STAGES - 1][i];
                num += d * d;
                den += (ynew[i] - ysti[i]) * (ynew[i] - ysti[i]);
            }
            if (den > 0.0 && isfinite(num)) {
                hlamb = h_last * sqrt(num / den);
                if (hlamb > 6.1) {
                    nonsti = 0;
                    if (++iasti >= 15)
                        stiff = 1;
                } else if (++nonsti == 6) {
                    iasti = 0;
                    stiff = 0;
                }
            }
        }
        status = check_state(L, ynew, Qnew);
        F->status = STATUS_COMPLETED;
        int have_dense = 0, event = mode_event(F, ynew, Qnew), switching = 0;
        double t_last = t_new, ystop[NY], tstop = t_new;
        if (status != STATUS_COMPLETED || event) {
            /* Locate the first instant in the step where a limit is crossed or a friction
             * mode changes: scan the dense output, then bisect, so the history ends at the
             * limit, or the next step starts in the new mode. */
            dense_prepare(F, t, h, y, ynew, K, Fd);
            have_dense = 1;
            double lo = 0.0, hi = 1.0;
            for (int k = 1; k <= 32; k++) {
                if (violates(F, L, t, h, y, Fd, k / 32.0)) {
                    hi = k / 32.0;
                    break;
                }
                lo = k / 32.0;
            }
            for (int k = 0; k < 60 && (hi - lo) * fabs(h) > 1e-15 * (1.0 + fabs(t)); k++) {
                double mid = 0.5 * (lo + hi);
                if (violates(F, L, t, h, y, Fd, mid))
                    hi = mid;
                else
                    lo = mid;
            }
            if (hi < 1.0) {
                dense_eval(Fd, y, hi, ystop);
                tstop = t + hi * h;
            } else {
                memcpy(ystop, ynew, sizeof ystop);
            }
            double Qs[NDOF];
            evaluate_force(F, tstop, ystop, Qs);
            F->status = STATUS_COMPLETED;
            int again = check_state(L, ystop, Qs); /* fills joint, value, bound */
            if (again != STATUS_COMPLETED) {
                status = again;
            } else if (mode_event(F, ystop, Qs)) { /* first a change of mode: go on */
                status = STATUS_COMPLETED;
                switching = 1;
            }
            t_last = t + lo * h;
        }
        /* Dense output on (t, t_last]: DOP853's 7th-order interpolant. */
        while (next < n_eval && t_eval[next] <= t_last) {
            double yi[NY];
            if (t_eval[next] == t_new) {
                memcpy(yi, ynew, sizeof yi);
            } else {
                if (!have_dense) {
                    dense_prepare(F, t, h, y, ynew, K, Fd);
                    have_dense = 1;
                }
                dense_eval(Fd, y, (t_eval[next] - t) / h, yi);
            }
            if (output_state(out, F, t_eval[next], yi))
                return -1;
            next++;
        }
        if (status != STATUS_COMPLETED) {
            t = tstop;
            if (out->data[(out->rows - 1) * ROW] != t && output_state(out, F, t, ystop))
                return -1;
            goto finished;
        }
        if (switching) { /* the next step starts at the change, in the new modes */
            t = tstop;
            memcpy(y, ystop, sizeof y);
            switch_modes(F, t, y);
            switches++;
            rhs(F, t, y, f, Q);
            F->status = STATUS_COMPLETED; /* a failure here is met again by the next step */
        } else {
            t = t_new;
            memcpy(y, ynew, sizeof y);
            memcpy(f, K[N_STAGES], sizeof f);
        }
        if (progress_steps > 0 && steps % progress_steps == 0 &&
            (status = report_progress(progress, t)) != STATUS_COMPLETED)
            goto finished;
    }

finished:
    t_stop = t;
    /* A run stopped between output times keeps its last state too (the history up to the
     * stop); a non-finite one is not kept (the last finite row says where it was). */
    if (status != STATUS_COMPLETED && out->rows > 0 && out->data[(out->rows - 1) * ROW] != t) {
        int finite = 1;
        for (int i = 0; i < NY; i++)
            finite &= isfinite(y[i]) != 0;
        if (finite && output_state(out, F, t, y))
            return -1;
    }
    R->status = status;
    R->stiff = stiff;
    R->every = every;
    R->t_stop = t_stop;
    R->h_last = h_last;
    R->hlamb = hlamb;
    R->steps = steps;
    R->rejected = rejected;
    R->switches = switches;
    return 0;
}

static PyObject *py_integrate(PyObject *self, PyObject *args, PyObject *kwargs)
{
    (void)self;
    static char *kw[] = {"y0", "t_eval", "t_end", "rtol", "atol", "max_step", "first_step",
                         "dt", "every", "force", "force_kind", "lower", "upper", "velocity",
                         "force_limit", "progress", "progress_steps", "max_steps",
                         "max_samples", "coulomb", "params", NULL};
    PyObject *y0_obj, *te_obj, *force_obj, *lo_obj, *up_obj, *ve_obj, *fl_obj, *progress;
    double t_end, rtol, atol, max_step, first_step, dt;
    int force_kind, progress_steps, every;
    /* The step budget (steps tried, accepted or rejected) and the most rows a fixed-step run
     * keeps (it keeps every so many steps to stay within); 0: no bound. */
    Py_ssize_t max_steps = 0, max_samples = 0;
    /* The joints' Coulomb friction, for the stick and slip of the adaptive steps (None: the
     * right-hand side as the kernels give it, sign(q') and all). */
    PyObject *coulomb_obj = Py_None;
    /* The run-time parameters for this run (None: those set last in this thread). */
    PyObject *params_obj = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOddddddiOiOOOOOi|nnOO", kw, &y0_obj,
                                     &te_obj, &t_end, &rtol, &atol, &max_step, &first_step, &dt,
                                     &every, &force_obj, &force_kind, &lo_obj, &up_obj, &ve_obj,
                                     &fl_obj, &progress, &progress_steps, &max_steps,
                                     &max_samples, &coulomb_obj, &params_obj))
        return NULL;
    if (params_obj != Py_None && set_parameters_from(params_obj) < 0)
        return NULL;
    if (every < 1)
        every = 1;
    PyArrayObject *keep[8] = {NULL};
    output_t out = {NULL, 0, 0};
    PyObject *result = NULL;
    const double *y0 = as_vector(y0_obj, &keep[0], NY, "y0");
    if (y0 == NULL)
        goto cleanup;
    npy_intp n_eval = 0;
    const double *t_eval = times_from(te_obj, &keep[1], &n_eval);
    if (t_eval == NULL)
        goto cleanup;
    limits_t L;
    if (limits_from(lo_obj, up_obj, ve_obj, fl_obj, &keep[2], &L))
        goto cleanup;

    forces_t F;
    memset(&F, 0, sizeof F);
    F.mode = force_kind;
    if (force_kind == FORCE_CONSTANT) {
        F.constant = as_vector(force_obj, &keep[6], NDOF, "force");
        if (F.constant == NULL)
            goto cleanup;
    } else if (force_kind == FORCE_C) {
        F.cfun = (force_fn)PyCapsule_GetPointer(force_obj, "robomodel.force");
        if (F.cfun == NULL)
            goto cleanup;
    } else {
        F.callable = force_obj;
    }
#ifdef ROBOMODEL_FRICTION
    if (coulomb_obj != Py_None && dt <= 0.0) {
        const double *c = as_vector(coulomb_obj, &keep[7], NDOF, "coulomb");
        if (c == NULL)
            goto cleanup;
        for (int i = 0; i < NDOF; i++) {
            F.coulomb[i] = c[i] > 0.0 ? c[i] : 0.0;
            F.modes |= F.coulomb[i] > 0.0;
        }
    }
#endif
    run_spec S = {y0, t_eval, n_eval, t_end, rtol, atol, max_step, first_step, dt,
                  every, progress_steps, max_steps, max_samples, progress};
    run_result R;
    if (integrate_run(&S, &F, &L, &out, &R))
        goto nomemory;
    {
        PyObject *ta = array_from(out.data, out.rows, 1, ROW, 0);
        PyObject *ya = array_from(out.data, out.rows, NY, ROW, 1);
        PyObject *qa = array_from(out.data, out.rows, NDOF, ROW, 1 + NY);
        PyObject *aa = array_from(out.data, out.rows, NDOF, ROW, 1 + NY + NDOF);
        if (ta && ya && qa && aa)
            result = Py_BuildValue(
                "{s:N,s:N,s:N,s:N,s:i,s:i,s:d,s:d,s:d,s:n,s:n,s:n,s:s,s:d,s:d,s:i,s:i,s:n}",
                "t", ta,
                "y", ya, "Q", qa, "qdd", aa, "status", R.status, "joint", L.joint, "value",
                L.value, "bound", L.bound, "t_stop", R.t_stop, "steps", (Py_ssize_t)R.steps,
                "rejected", (Py_ssize_t)R.rejected, "nfev", F.nfev, "message", F.message, "h",
                R.h_last, "hlamb", R.hlamb, "stiff", R.stiff, "every", R.every, "switches",
                (Py_ssize_t)R.switches);
        else {
            Py_XDECREF(ta);
            Py_XDECREF(ya);
            Py_XDECREF(qa);
            Py_XDECREF(aa);
        }
    }
    goto cleanup;
nomemory:
    PyErr_NoMemory();
cleanup:
    free(out.data);
    for (int k = 0; k < 8; k++)
        Py_XDECREF(keep[k]);
    return result;
}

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

/* Many runs in one call: point k starts from y0[k] with the run-time parameters
 * params[k] and the forces forces[k] (constant) or the compiled force function, each with
 * its own step control; the same code as integrate(), so each run's result is the one
 * integrate() gives it alone. The GIL is released for the whole batch. */
static PyObject *py_integrate_batch(PyObject *self, PyObject *args, PyObject *kwargs)
{
    (void)self;
    static char *kw[] = {"y0", "t_eval", "t_end", "rtol", "atol", "max_step", "first_step",
                         "dt", "every", "force", "force_kind", "lower", "upper", "velocity",
                         "force_limit", "max_steps", "max_samples", "coulomb", "params",
                         NULL};
    PyObject *y0_obj, *te_obj, *force_obj, *lo_obj, *up_obj, *ve_obj, *fl_obj;
    PyObject *coulomb_obj = Py_None, *params_obj = Py_None;
    double t_end, rtol, atol, max_step, first_step, dt;
    int force_kind, every;
    Py_ssize_t max_steps = 0, max_samples = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOddddddiOiOOOO|nnOO", kw, &y0_obj,
                                     &te_obj, &t_end, &rtol, &atol, &max_step, &first_step, &dt,
                                     &every, &force_obj, &force_kind, &lo_obj, &up_obj, &ve_obj,
                                     &fl_obj, &max_steps, &max_samples, &coulomb_obj,
                                     &params_obj))
        return NULL;
    if (every < 1)
        every = 1;
    if (force_kind != FORCE_CONSTANT && force_kind != FORCE_C) {
        PyErr_SetString(PyExc_ValueError,
                        "integrate_batch: the forces must be constants or compiled (no Python)");
        return NULL;
    }
    PyArrayObject *keep[9] = {NULL};
    output_t out = {NULL, 0, 0};
    PyObject *result = NULL;
    npy_intp *offsets = NULL;
    int *status = NULL, *joint = NULL, *stiff = NULL;
    double *t_stop = NULL, *value = NULL, *bound = NULL, *h_last = NULL, *hlamb = NULL;
    npy_intp *steps = NULL, *rejected = NULL, *nfev = NULL, *switches = NULL;
    char (*messages)[512] = NULL;
    /* Each run's tool point at its last sample, and T, P at its first and last, in the
     * run's parameters: what a sweep's metrics need and only the run can give cheaply. */
    double *tool_end = NULL, *energy_start = NULL, *energy_end = NULL;
    keep[0] = as_matrix(y0_obj, -1, NY, "y0");
    if (keep[0] == NULL)
        goto cleanup;
    npy_intp count = PyArray_DIM(keep[0], 0);
    const double *y0 = PyArray_DATA(keep[0]);
    npy_intp n_eval = 0;
    const double *t_eval = times_from(te_obj, &keep[1], &n_eval);
    if (t_eval == NULL)
        goto cleanup;
    limits_t L0;
    if (limits_from(lo_obj, up_obj, ve_obj, fl_obj, &keep[2], &L0))
        goto cleanup;
    const double *constant = NULL;
    force_fn cfun = NULL;
    if (force_kind == FORCE_CONSTANT) {
        keep[6] = as_matrix(force_obj, count, NDOF, "force");
        if (keep[6] == NULL)
            goto cleanup;
        constant = PyArray_DATA(keep[6]);
    } else {
        cfun = (force_fn)PyCapsule_GetPointer(force_obj, "robomodel.force");
        if (cfun == NULL)
            goto cleanup;
    }
    double coulomb[NDOF];
    int modes = 0;
    for (int i = 0; i < NDOF; i++)
        coulomb[i] = 0.0;
#ifdef ROBOMODEL_FRICTION
    if (coulomb_obj != Py_None && dt <= 0.0) {
        const double *c = as_vector(coulomb_obj, &keep[7], NDOF, "coulomb");
        if (c == NULL)
            goto cleanup;
        for (int i = 0; i < NDOF; i++) {
            coulomb[i] = c[i] > 0.0 ? c[i] : 0.0;
            modes |= coulomb[i] > 0.0;
        }
    }
#endif
    const double *params = NULL;
    if (params_obj != Py_None) {
        keep[8] = as_matrix(params_obj, count, NPARAM, "params");
        if (keep[8] == NULL)
            goto cleanup;
        params = PyArray_DATA(keep[8]);
    }
    offsets = calloc((size_t)count + 1, sizeof *offsets);
    status = calloc((size_t)count + 1, sizeof *status);
    joint = calloc((size_t)count + 1, sizeof *joint);
    stiff = calloc((size_t)count + 1, sizeof *stiff);
    t_stop = calloc((size_t)count + 1, sizeof *t_stop);
    value = calloc((size_t)count + 1, sizeof *value);
    bound = calloc((size_t)count + 1, sizeof *bound);
    h_last = calloc((size_t)count + 1, sizeof *h_last);
    hlamb = calloc((size_t)count + 1, sizeof *hlamb);
    steps = calloc((size_t)count + 1, sizeof *steps);
    rejected = calloc((size_t)count + 1, sizeof *rejected);
    nfev = calloc((size_t)count + 1, sizeof *nfev);
    switches = calloc((size_t)count + 1, sizeof *switches);
    messages = calloc((size_t)count + 1, sizeof *messages);
    tool_end = calloc(3 * (size_t)count + 1, sizeof *tool_end);
    energy_start = calloc(2 * (size_t)count + 1, sizeof *energy_start);
    energy_end = calloc(2 * (size_t)count + 1, sizeof *energy_end);
    if (!offsets || !status || !joint || !stiff || !t_stop || !value || !bound || !h_last ||
        !hlamb || !steps || !rejected || !nfev || !switches || !messages || !tool_end ||
        !energy_start || !energy_end)
        goto nomemory;
    int failed = 0;
#if NPARAM > 0
    double saved[NPARAM];
    memcpy(saved, param, sizeof saved);
#endif
    Py_BEGIN_ALLOW_THREADS
    for (npy_intp k = 0; k < count && !failed; k++) {
#if NPARAM > 0
        if (params != NULL)
            memcpy(param, params + k * NPARAM, sizeof param);
#endif
        forces_t F;
        memset(&F, 0, sizeof F);
        F.mode = force_kind;
        F.constant = constant != NULL ? constant + k * NDOF : NULL;
        F.cfun = cfun;
        memcpy(F.coulomb, coulomb, sizeof coulomb);
        F.modes = modes;
        limits_t L = L0;
        run_spec S = {y0 + k * NY, t_eval, n_eval, t_end, rtol, atol, max_step, first_step,
                      dt, every, 0, max_steps, max_samples, NULL};
        run_result R;
        if (integrate_run(&S, &F, &L, &out, &R)) {
            failed = 1;
            break;
        }
        offsets[k + 1] = out.rows;
        {
            const double *first = out.data + offsets[k] * ROW + 1;
            const double *last = out.data + (out.rows - 1) * ROW + 1;
            const double *in[2] = {first, first + NDOF};
            w_energy(in, energy_start + 2 * k);
            in[0] = last;
            in[1] = last + NDOF;
            w_energy(in, energy_end + 2 * k);
            k_tool(last, tool_end + 3 * k);
        }
        status[k] = R.status;
        joint[k] = L.joint;
        stiff[k] = R.stiff;
        t_stop[k] = R.t_stop;
        value[k] = L.value;
        bound[k] = L.bound;
        h_last[k] = R.h_last;
        hlamb[k] = R.hlamb;
        steps[k] = R.steps;
        rejected[k] = R.rejected;
        nfev[k] = F.nfev;
        switches[k] = R.switches;
        memcpy(messages[k], F.message, sizeof F.message);
    }
    Py_END_ALLOW_THREADS
#if NPARAM > 0
    memcpy(param, saved, sizeof saved);
#endif
    if (failed)
        goto nomemory;
    {
        npy_intp dims[1] = {count};
        PyObject *ta = array_from(out.data, out.rows, 1, ROW, 0);
        PyObject *ya = array_from(out.data, out.rows, NY, ROW, 1);
        PyObject *qa = array_from(out.data, out.rows, NDOF, ROW, 1 + NY);
        PyObject *aa = array_from(out.data, out.rows, NDOF, ROW, 1 + NY + NDOF);
        npy_intp odims[1] = {count + 1};
        PyObject *oa = PyArray_SimpleNew(1, odims, NPY_INTP);
        PyObject *sa = PyArray_SimpleNew(1, dims, NPY_INT);
        PyObject *ja = PyArray_SimpleNew(1, dims, NPY_INT);
        PyObject *sti = PyArray_SimpleNew(1, dims, NPY_INT);
        PyObject *tsa = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
        PyObject *va = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
        PyObject *ba = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
        PyObject *ha = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
        PyObject *hla = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
        PyObject *sta = PyArray_SimpleNew(1, dims, NPY_INTP);
        PyObject *ra = PyArray_SimpleNew(1, dims, NPY_INTP);
        PyObject *na = PyArray_SimpleNew(1, dims, NPY_INTP);
        PyObject *swa = PyArray_SimpleNew(1, dims, NPY_INTP);
        PyObject *ma = PyList_New(count);
        PyObject *tea = array_from(tool_end, count, 3, 3, 0);
        PyObject *esa = array_from(energy_start, count, 2, 2, 0);
        PyObject *eea = array_from(energy_end, count, 2, 2, 0);
        int built = 0; /* Py_BuildValue was called: it owns every "N" object, also failing */
        if (ta && ya && qa && aa && oa && sa && ja && sti && tsa && va && ba && ha && hla &&
            sta && ra && na && swa && ma && tea && esa && eea) {
            memcpy(PyArray_DATA((PyArrayObject *)oa), offsets, (count + 1) * sizeof(npy_intp));
            memcpy(PyArray_DATA((PyArrayObject *)sa), status, count * sizeof(int));
            memcpy(PyArray_DATA((PyArrayObject *)ja), joint, count * sizeof(int));
            memcpy(PyArray_DATA((PyArrayObject *)sti), stiff, count * sizeof(int));
            memcpy(PyArray_DATA((PyArrayObject *)tsa), t_stop, count * sizeof(double));
            memcpy(PyArray_DATA((PyArrayObject *)va), value, count * sizeof(double));
            memcpy(PyArray_DATA((PyArrayObject *)ba), bound, count * sizeof(double));
            memcpy(PyArray_DATA((PyArrayObject *)ha), h_last, count * sizeof(double));
            memcpy(PyArray_DATA((PyArrayObject *)hla), hlamb, count * sizeof(double));
            memcpy(PyArray_DATA((PyArrayObject *)sta), steps, count * sizeof(npy_intp));
            memcpy(PyArray_DATA((PyArrayObject *)ra), rejected, count * sizeof(npy_intp));
            memcpy(PyArray_DATA((PyArrayObject *)na), nfev, count * sizeof(npy_intp));
            memcpy(PyArray_DATA((PyArrayObject *)swa), switches, count * sizeof(npy_intp));
            int ok = 1;
            for (npy_intp k = 0; k < count && ok; k++) {
                PyObject *m = PyUnicode_DecodeUTF8(messages[k], strlen(messages[k]), "replace");
                ok = m != NULL;
                if (ok)
                    PyList_SET_ITEM(ma, k, m);
            }
            if (ok) {
                built = 1;
                result = Py_BuildValue(
                    "{s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,s:N,"
                    "s:N,s:N,s:N}",
                    "t", ta, "y", ya, "Q", qa, "qdd", aa, "offsets", oa, "status", sa,
                    "joint", ja, "stiff", sti, "t_stop", tsa, "value", va, "bound", ba, "h",
                    ha, "hlamb", hla, "steps", sta, "rejected", ra, "nfev", na, "switches",
                    swa, "message", ma, "tool_end", tea, "energy_start", esa, "energy_end",
                    eea);
            } else {
                Py_DECREF(ma);
                ma = NULL;
            }
        }
        if (!built) {
            PyObject *all[] = {ta, ya, qa, aa, oa, sa, ja, sti, tsa, va, ba, ha, hla, sta, ra,
                               na, swa, ma, tea, esa, eea};
            for (size_t k = 0; k < sizeof all / sizeof all[0]; k++)
                Py_XDECREF(all[k]);
        }
    }
    goto cleanup;
nomemory:
    PyErr_NoMemory();
cleanup:
    free(out.data);
    free(offsets);
    free(status);
    free(joint);
    free(stiff);
    free(t_stop);
    free(value);
    free(bound);
    free(h_last);
    free(hlamb);
    free(steps);
    free(rejected);
    free(nfev);
    free(switches);
    free(messages);
    free(tool_end);
    free(energy_start);
    free(energy_end);
    for (int k = 0; k < 9; k++)
        Py_XDECREF(keep[k]);
    return result;
}

/* ---- module -------------------------------------------------------------------------- */

static PyMethodDef METHODS[] = {
    {"mass_matrix", (PyCFunction)(void (*)(void))py_mass_matrix, METH_FASTCALL,
     "mass_matrix(q) -> M, (n, n) or (N, n, n)"},
    {"coriolis_matrix", (PyCFunction)(void (*)(void))py_coriolis_matrix, METH_FASTCALL,
     "coriolis_matrix(q, qd) -> C, (n, n) or (N, n, n)"},
    {"gravity", (PyCFunction)(void (*)(void))py_gravity, METH_FASTCALL,
     "gravity(q) -> g, (n,) or (N, n)"},
    {"bias", (PyCFunction)(void (*)(void))py_bias, METH_FASTCALL,
     "bias(q, qd) -> h = C qd + g, (n,) or (N, n)"},
    {"forward_dynamics", (PyCFunction)(void (*)(void))py_forward_dynamics, METH_FASTCALL,
     "forward_dynamics(q, qd, tau) -> qdd, (n,) or (N, n)"},
    {"inverse_dynamics", (PyCFunction)(void (*)(void))py_inverse_dynamics, METH_FASTCALL,
     "inverse_dynamics(q, qd, qdd) -> tau, (n,) or (N, n)"},
    {"tool", (PyCFunction)(void (*)(void))py_tool, METH_FASTCALL,
     "tool(q) -> gripper point in O_0, (3,) or (N, 3), m"},
    {"jacobian", (PyCFunction)(void (*)(void))py_jacobian, METH_FASTCALL,
     "jacobian(q) -> geometric Jacobian, (6, n) or (N, 6, n)"},
    {"frames", (PyCFunction)(void (*)(void))py_frames, METH_FASTCALL,
     "frames(q) -> A_0i, (n, 4, 4) or (N, n, 4, 4)"},
    {"energy", (PyCFunction)(void (*)(void))py_energy, METH_FASTCALL,
     "energy(q, qd) -> (T, P), (2,) or (N, 2), J"},
    {"integrate", (PyCFunction)(void (*)(void))py_integrate, METH_VARARGS | METH_KEYWORDS,
     "integrate(...) -> dict; see robomodel.studies.simulation"},
    {"integrate_batch", (PyCFunction)(void (*)(void))py_integrate_batch,
     METH_VARARGS | METH_KEYWORDS,
     "integrate_batch(...) -> dict of the runs' rows and outcomes; see robomodel.studies.batch"},
    {"set_parameters", (PyCFunction)py_set_parameters, METH_O,
     "set_parameters(p): this thread's run-time parameters, (NPARAM,)"},
    {"parameters", (PyCFunction)py_get_parameters, METH_NOARGS,
     "parameters() -> this thread's run-time parameters, (NPARAM,)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef MODULE = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1, METHODS};

PyMODINIT_FUNC PyInit_@MODULE@(void)
{
    import_array();
    PyObject *m = PyModule_Create(&MODULE);
    if (m == NULL)
        return NULL;
    PyModule_AddIntConstant(m, "NDOF", NDOF);
    PyModule_AddIntConstant(m, "NPARAM", NPARAM);
    PyModule_AddIntConstant(m, "NY", NY);
    return m;
}
