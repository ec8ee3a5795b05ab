/* robomodel runtime: the DOP853 / RK4 integrator of a robot's equations of motion, with its
 * guardrails (limits located on the dense output), the stick and slip of Coulomb friction
 * and a step budget. A part of csrc/runtime.c (runtime_source pastes it in); sizes are the
 * kernel table's. */

typedef void (*force_fn)(double t, const double *q, const double *qd, double *Q);

/* dst = src, n doubles: a loop, not memcpy, for the few entries of a state (a call of the
 * library's memcpy per copy was a tenth of a right-hand side's time). */
static inline void copy(double *dst, const double *src, int n)
{
    for (int i = 0; i < n; i++)
        dst[i] = src[i];
}

typedef struct {
    const robomodel_kernels *k;
    int n, ny; /* the joints; the state q, q', W (, W_f) */
    int mode;
    const double *constant;
    force_fn cfun;
    PyObject *callable;
    int hold;     /* zero-order hold: use `held` instead of evaluating */
    double *held; /* n */
    int status;   /* first failure seen in a right-hand side */
    Py_ssize_t nfev;
    char message[512];
    /* Stick and slip of Coulomb friction (adaptive steps only, see mode_dynamics): each
     * joint with coulomb[i] > 0 slips one way (slip[i] = +1 or -1, its friction
     * coulomb[i]*slip[i] over the whole step) or sticks (slip[i] = 0, q'_i = 0). */
    int modes;
    double *coulomb; /* n */
    int *slip;       /* n */
} forces_t;

/* A force that is not a finite number stops the run (it would only shrink the step). */
static int check_force(forces_t *F, double t, const double *Q)
{
    const int n = F->n;
    for (int i = 0; i < n; i++)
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
    const int n = F->n;
    if (F->hold) {
        copy(Q, F->held, n);
        return 0;
    }
    if (F->mode == FORCE_CONSTANT) {
        copy(Q, F->constant, n);
        return 0;
    }
    if (F->mode == FORCE_C) {
        F->cfun(t, y, y + n, Q);
        return check_force(F, t, Q);
    }
    npy_intp dims[1] = {n};
    PyObject *q = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
    PyObject *qd = PyArray_SimpleNew(1, dims, NPY_DOUBLE);
    PyObject *r = NULL, *a = NULL;
    if (q == NULL || qd == NULL)
        goto error;
    memcpy(PyArray_DATA((PyArrayObject *)q), y, n * sizeof(double));
    memcpy(PyArray_DATA((PyArrayObject *)qd), y + n, n * sizeof(double));
    {
        /* the callback may evaluate another binding of this robot's parameters */
        const int np = F->k->nparam;
        double saved[np > 0 ? np : 1];
        F->k->get_parameters(saved);
        r = PyObject_CallFunction(F->callable, "dOO", t, q, qd);
        F->k->set_parameters(saved);
    }
    if (r == NULL)
        goto error;
    a = PyArray_FROMANY(r, NPY_DOUBLE, 0, 1, NPY_ARRAY_IN_ARRAY);
    if (a == NULL)
        goto error;
    if (PyArray_SIZE((PyArrayObject *)a) != n) {
        PyErr_Format(PyExc_ValueError, "the force function returned %zd values, expected %d",
                     (Py_ssize_t)PyArray_SIZE((PyArrayObject *)a), n);
        goto error;
    }
    memcpy(Q, PyArray_DATA((PyArrayObject *)a), n * sizeof(double));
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
    for (int i = 0; i < n; i++)
        Q[i] = NAN;
    return -1;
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
    const robomodel_kernels *k = F->k;
    const int n = F->n;
    const double *qd = y + n;
    double tau[n];
    int stuck = 0;
    for (int i = 0; i < n; i++) {
        /* the kernels apply coulomb*sign(q'): replace it by the mode's (0 = 0 where stuck) */
        tau[i] = Q[i] - F->coulomb[i] * ((double)F->slip[i] - sign_of(qd[i]));
        if (hold != NULL)
            hold[i] = 0.0;
        stuck += F->coulomb[i] > 0.0 && F->slip[i] == 0;
    }
    if (!stuck)
        return k->forward(y, qd, tau, qdd);
    double M[n * n], h[n], A[n * n], x[n];
    int free_[n], m = 0;
    k->mass(y, M);
    k->bias(y, qd, h);
    for (int i = 0; i < n; i++)
        if (!(F->coulomb[i] > 0.0 && F->slip[i] == 0))
            free_[m++] = i;
    for (int r = 0; r < m; r++) {
        for (int c = 0; c < m; c++)
            A[r * m + c] = M[free_[r] * n + free_[c]];
        x[r] = tau[free_[r]] - h[free_[r]];
    }
    if (m > 0 && cholesky_solve(A, x, m))
        return 1;
    for (int i = 0; i < n; i++)
        qdd[i] = 0.0;
    for (int r = 0; r < m; r++)
        qdd[free_[r]] = x[r];
    if (hold != NULL)
        for (int i = 0; i < n; i++) {
            if (!(F->coulomb[i] > 0.0 && F->slip[i] == 0))
                continue;
            double s = tau[i] - h[i];
            for (int k = 0; k < n; k++)
                s -= M[i * n + k] * qdd[k];
            hold[i] = s;
        }
    return 0;
}

/* dy/dt for y = (q, q', W) or (q, q', W, W_f); Q receives the generalized forces used. */
static void rhs(forces_t *F, double t, const double *y, double *dy, double *Q)
{
    const int n = F->n, ny = F->ny;
    F->nfev++;
    if (evaluate_force(F, t, y, Q)) {
        for (int i = 0; i < ny; i++)
            dy[i] = NAN;
        return;
    }
    const double *qd = y + n;
    copy(dy, qd, n);
    int failed = F->modes ? mode_dynamics(F, y, Q, dy + n, NULL)
                          : F->k->forward(y, qd, Q, dy + n);
    if (failed) {
        /* A state that overflowed fails the factorization too: say which it was. */
        int finite = 1;
        for (int i = 0; i < 2 * n; i++)
            finite &= isfinite(y[i]) != 0;
        if (F->status == STATUS_COMPLETED)
            F->status = finite ? STATUS_SINGULAR_MASS_MATRIX : STATUS_NON_FINITE_STATE;
        for (int i = n; i < ny; i++)
            dy[i] = NAN;
        return;
    }
    double w = 0.0;
    for (int i = 0; i < n; i++)
        w += qd[i] * Q[i];
    dy[2 * n] = w;
    if (F->k->friction == NULL)
        return;
    double fr[n], wf = 0.0;
    F->k->friction(qd, fr);
    for (int i = 0; i < n; i++) {
        if (F->modes) /* the Coulomb friction of the joint's mode */
            fr[i] += F->coulomb[i] * ((double)F->slip[i] - sign_of(qd[i]));
        wf += qd[i] * fr[i];
    }
    dy[2 * n + 1] = wf;
}

/* Growable output: rows of t, y (ny), Q (n), q'' (n). */
typedef struct {
    double *data;
    npy_intp rows, capacity;
    int n, ny, row; /* row = 1 + ny + 2 n doubles */
} output_t;

static output_t output_new(int n, int ny)
{
    output_t o = {NULL, 0, 0, n, ny, 1 + ny + 2 * n};
    return o;
}

static int output_push(output_t *o, double t, const double *y, const double *Q,
                       const double *ydot)
{
    const int n = o->n, ny = o->ny, ROW = o->row;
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
    memcpy(r + 1, y, ny * sizeof(double));
    memcpy(r + 1 + ny, Q, n * sizeof(double));
    memcpy(r + 1 + ny + n, ydot + n, n * sizeof(double));
    o->rows++;
    return 0;
}

/* Record an output point: forces and accelerations are evaluated at the state itself. */
static int output_state(output_t *o, forces_t *F, double t, const double *y)
{
    double Q[F->n], dy[F->ny];
    int status = F->status;
    rhs(F, t, y, dy, Q);
    F->nfev--; /* not an integration stage */
    F->status = status;
    return output_push(o, t, y, Q, dy);
}

typedef struct {
    const double *lower, *upper, *velocity, *force;
    int n, ny;
    int joint;
    double value, bound;
} limits_t;

static int check_state(limits_t *L, const double *y, const double *Q)
{
    const int n = L->n, ny = L->ny;
    for (int i = 0; i < ny; i++)
        if (!isfinite(y[i])) {
            L->joint = i < 2 * n ? i % n : -1;
            L->value = y[i];
            return STATUS_NON_FINITE_STATE;
        }
    for (int i = 0; i < n; i++) {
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
        if (fabs(y[n + i]) > L->velocity[i]) {
            L->value = y[n + i];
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

static double rms_norm(const double *x, const double *scale, int ny)
{
    double s = 0.0;
    for (int i = 0; i < ny; i++)
        s += (x[i] / scale[i]) * (x[i] / scale[i]);
    return sqrt(s / ny);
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

/* The integrator's stops from the four vectors of n (NULL with an exception where one is
 * not); keep[0..3] own the arrays. */
static int limits_from(int n, int ny, PyObject *lo, PyObject *up, PyObject *ve, PyObject *fl,
                       PyArrayObject **keep, limits_t *L)
{
    memset(L, 0, sizeof *L);
    L->n = n;
    L->ny = ny;
    L->lower = as_vector(lo, &keep[0], n, "lower");
    L->upper = L->lower ? as_vector(up, &keep[1], n, "upper") : NULL;
    L->velocity = L->upper ? as_vector(ve, &keep[2], n, "velocity") : NULL;
    L->force = L->velocity ? as_vector(fl, &keep[3], n, "force_limit") : NULL;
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

/* acc = sum_j a[j] K[j] over the first `stages` stages. Stage by stage over rows of K (the
 * accesses contiguous, where the state's width is known only at run time), each entry summed
 * in the order of j: the sums of scipy's DOP853, bitwise. */
static void weighted_sum(int ny, int stages, const double *a, double K[][ny], double *acc)
{
    for (int i = 0; i < ny; i++)
        acc[i] = 0.0;
    for (int j = 0; j < stages; j++) {
        const double c = a[j];
        const double *row = K[j];
        for (int i = 0; i < ny; i++)
            acc[i] += c * row[i];
    }
}

/* The coefficients of DOP853's dense output over a step of size h from (t, y). */
static void dense_prepare(forces_t *F, int ny, double t, double h, const double *y,
                          const double *ynew, double K[16][ny], double Fd[7][ny])
{
    double ytmp[ny], Q[F->n], acc[4][ny];
    int status = F->status;
    for (int s = N_STAGES + 1; s < N_STAGES_EXTENDED; s++) {
        weighted_sum(ny, s, DOP_A[s], K, ytmp);
        for (int i = 0; i < ny; i++)
            ytmp[i] = y[i] + h * ytmp[i];
        rhs(F, t + DOP_C[s] * h, ytmp, K[s], Q);
    }
    for (int r = 0; r < 4; r++)
        weighted_sum(ny, N_STAGES_EXTENDED, DOP_D[r], K, acc[r]);
    F->status = status;
    for (int i = 0; i < ny; i++) {
        double dyv = ynew[i] - y[i];
        Fd[0][i] = dyv;
        Fd[1][i] = h * K[0][i] - dyv;
        Fd[2][i] = 2.0 * dyv - h * (K[N_STAGES][i] + K[0][i]);
        for (int r = 0; r < 4; r++)
            Fd[3 + r][i] = h * acc[r][i];
    }
}

/* The state at the fraction x of the step (as scipy's Dop853DenseOutput). */
static void dense_eval(int ny, double Fd[7][ny], const double *y, double x, double *yi)
{
    for (int i = 0; i < ny; i++) {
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
    const int n = F->n;
    if (!F->modes)
        return 0;
    int stuck = 0;
    for (int i = 0; i < n; i++) {
        if (!(F->coulomb[i] > 0.0))
            continue;
        if (F->slip[i] != 0 && (double)F->slip[i] * y[n + i] < 0.0)
            return 1;
        stuck += F->slip[i] == 0;
    }
    double qdd[n], hold[n];
    if (!stuck || mode_dynamics(F, y, Q, qdd, hold)) /* M fails: the integrator says so */
        return 0;
    for (int i = 0; i < n; i++)
        if (F->coulomb[i] > 0.0 && F->slip[i] == 0 && fabs(hold[i]) > F->coulomb[i])
            return 1;
    return 0;
}

/* The modes at (t, y): a slipping joint that came to rest sticks there (q'_i = 0 exactly);
 * then, while a stuck joint needs more than its Coulomb friction, the one that needs the
 * most beyond it slips the way it is pushed (the sign of the friction it would need). */
static void switch_modes(forces_t *F, double t, double *y)
{
    const int n = F->n;
    double Q[n], qdd[n], hold[n];
    int status = F->status;
    for (int i = 0; i < n; i++)
        if (F->coulomb[i] > 0.0 && (double)F->slip[i] * y[n + i] <= 0.0) {
            y[n + i] = 0.0;
            F->slip[i] = 0;
        }
    for (int pass = 0; pass < n; pass++) {
        evaluate_force(F, t, y, Q);
        if (F->status != status || mode_dynamics(F, y, Q, qdd, hold))
            break; /* the next right-hand side reports it */
        int worst = -1;
        double excess = 0.0;
        for (int i = 0; i < n; i++)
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

static int violates(forces_t *F, limits_t *L, int ny, double t, double h, const double *y,
                    double Fd[7][ny], double x)
{
    double yi[ny], Q[F->n];
    int status = F->status;
    dense_eval(ny, Fd, y, x, yi);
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
    const int n = F->n, ny = F->ny;
    const double *y0 = S->y0, *t_eval = S->t_eval;
    npy_intp n_eval = S->n_eval;
    double t_end = S->t_end, rtol = S->rtol, atol = S->atol, max_step = S->max_step;
    double first_step = S->first_step, dt = S->dt;
    int every = S->every, progress_steps = S->progress_steps;
    Py_ssize_t max_steps = S->max_steps, max_samples = S->max_samples;
    PyObject *progress = S->progress;
    npy_intp switches = 0; /* changes of friction mode */

    double t = t_eval[0], y[ny], f[ny], Q[n], Qnew[n];
    double K[16][ny], ytmp[ny], ynew[ny], scale[ny], e3[ny], e5[ny], ysti[ny];
    double Fd[7][ny];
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
        for (int i = 0; i < n; i++)
            F->slip[i] = (int)sign_of(y[n + i]);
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
            double k2[ny], k3[ny], k4[ny], Qs[n], yprev[ny], tprev = t;
            memcpy(yprev, y, sizeof y);
            memcpy(F->held, Q, sizeof Q);
            F->hold = 1;
            for (int i = 0; i < ny; i++) ytmp[i] = y[i] + 0.5 * hstep * f[i];
            rhs(F, t + 0.5 * hstep, ytmp, k2, Qs);
            for (int i = 0; i < ny; i++) ytmp[i] = y[i] + 0.5 * hstep * k2[i];
            rhs(F, t + 0.5 * hstep, ytmp, k3, Qs);
            for (int i = 0; i < ny; i++) ytmp[i] = y[i] + hstep * k3[i];
            rhs(F, tn, ytmp, k4, Qs);
            for (int i = 0; i < ny; i++)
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
                for (int i = 0; i < ny; i++)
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
    for (int i = 0; i < ny; i++)
        scale[i] = atol + fabs(y[i]) * rtol;
    if (first_step > 0.0) {
        h_abs = first_step;
    } else {
        double d0 = rms_norm(y, scale, ny), d1 = rms_norm(f, scale, ny), h0, h1, d2;
        double span = fabs(t_end - t);
        h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
        if (h0 > span) h0 = span;
        for (int i = 0; i < ny; i++) ytmp[i] = y[i] + h0 * f[i];
        rhs(F, t + h0, ytmp, K[1], Qnew);
        for (int i = 0; i < ny; i++) e5[i] = K[1][i] - f[i];
        d2 = rms_norm(e5, scale, ny) / h0;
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
            copy(K[0], f, ny);
            for (int s = 1; s < N_STAGES; s++) {
                weighted_sum(ny, s, DOP_A[s], K, ytmp);
                for (int i = 0; i < ny; i++)
                    ytmp[i] = y[i] + h * ytmp[i];
                rhs(F, t + DOP_C[s] * h, ytmp, K[s], Qnew);
                if (s == N_STAGES - 1) /* the last stage, at t + h: for the stiffness test */
                    copy(ysti, ytmp, ny);
            }
            weighted_sum(ny, N_STAGES, DOP_B, K, ynew);
            for (int i = 0; i < ny; i++)
                ynew[i] = y[i] + h * ynew[i];
            rhs(F, t_new, ynew, K[N_STAGES], Qnew);
            double n5 = 0.0, n3 = 0.0;
            weighted_sum(ny, N_STAGES + 1, DOP_E5, K, e5);
            weighted_sum(ny, N_STAGES + 1, DOP_E3, K, e3);
            for (int i = 0; i < ny; i++) {
                scale[i] = atol + fmax(fabs(y[i]), fabs(ynew[i])) * rtol;
                e5[i] = e5[i] / scale[i];
                e3[i] = e3[i] / scale[i];
                n5 += e5[i] * e5[i];
                n3 += e3[i] * e3[i];
            }
            double err = (n5 == 0.0 && n3 == 0.0) ? 0.0
                         : fabs(h) * n5 / sqrt((n5 + 0.01 * n3) * ny);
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
            for (int i = 0; i < 2 * n; i++) {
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
        double t_last = t_new, ystop[ny], tstop = t_new;
        if (status != STATUS_COMPLETED || event) {
            /* Locate the first instant in the step where a limit is crossed or a friction
             * mode changes: scan the dense output, then bisect, so the history ends at the
             * limit, or the next step starts in the new mode. */
            dense_prepare(F, ny, t, h, y, ynew, K, Fd);
            have_dense = 1;
            double lo = 0.0, hi = 1.0;
            for (int k = 1; k <= 32; k++) {
                if (violates(F, L, ny, t, h, y, Fd, k / 32.0)) {
                    hi = k / 32.0;
                    break;
                }
                lo = k / 32.0;
            }
            for (int k = 0; k < 60 && (hi - lo) * fabs(h) > 1e-15 * (1.0 + fabs(t)); k++) {
                double mid = 0.5 * (lo + hi);
                if (violates(F, L, ny, t, h, y, Fd, mid))
                    hi = mid;
                else
                    lo = mid;
            }
            if (hi < 1.0) {
                dense_eval(ny, Fd, y, hi, ystop);
                tstop = t + hi * h;
            } else {
                memcpy(ystop, ynew, sizeof ystop);
            }
            double Qs[n];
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
            double yi[ny];
            if (t_eval[next] == t_new) {
                memcpy(yi, ynew, sizeof yi);
            } else {
                if (!have_dense) {
                    dense_prepare(F, ny, t, h, y, ynew, K, Fd);
                    have_dense = 1;
                }
                dense_eval(ny, Fd, y, (t_eval[next] - t) / h, yi);
            }
            if (output_state(out, F, t_eval[next], yi))
                return -1;
            next++;
        }
        if (status != STATUS_COMPLETED) {
            t = tstop;
            if (out->data[(out->rows - 1) * out->row] != t && output_state(out, F, t, ystop))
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
            copy(y, ynew, ny);
            copy(f, K[N_STAGES], ny);
        }
        if (progress_steps > 0 && steps % progress_steps == 0 &&
            (status = report_progress(progress, t)) != STATUS_COMPLETED)
            goto finished;
    }

finished:
    t_stop = t;
    /* A run stopped between output times keeps its last state too (the history up to the
     * stop); a non-finite one is not kept (the last finite row says where it was). */
    if (status != STATUS_COMPLETED && out->rows > 0 && out->data[(out->rows - 1) * out->row] != t) {
        int finite = 1;
        for (int i = 0; i < ny; i++)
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

/* ---- the options of a call ----------------------------------------------------------------- */

/* What integrate() and integrate_batch() are asked, by keyword (see py_integrate for the
 * meaning of each): one struct filled from a table of its fields. */
typedef struct {
    PyObject *y0, *t_eval, *force, *lower, *upper, *velocity, *force_limit;
    PyObject *progress, *coulomb, *params;
    double t_end, rtol, atol, max_step, first_step, dt;
    int every, force_kind, progress_steps;
    Py_ssize_t max_steps, max_samples;
} run_options;

typedef struct {
    const char *name;
    char kind; /* 'O' an object, 'd' a double, 'i' an int, 'n' a Py_ssize_t */
    size_t offset;
    int required;
} option_field;

#define OPTION(name, kind, required) {#name, kind, offsetof(run_options, name), required}
static const option_field RUN_OPTIONS[] = {
    OPTION(y0, 'O', 1),         OPTION(t_eval, 'O', 1),     OPTION(t_end, 'd', 1),
    OPTION(rtol, 'd', 1),       OPTION(atol, 'd', 1),       OPTION(max_step, 'd', 1),
    OPTION(first_step, 'd', 1), OPTION(dt, 'd', 1),         OPTION(every, 'i', 1),
    OPTION(force, 'O', 1),      OPTION(force_kind, 'i', 1), OPTION(lower, 'O', 1),
    OPTION(upper, 'O', 1),      OPTION(velocity, 'O', 1),   OPTION(force_limit, 'O', 1),
    OPTION(progress, 'O', 0),   OPTION(progress_steps, 'i', 0), OPTION(max_steps, 'n', 0),
    OPTION(max_samples, 'n', 0), OPTION(coulomb, 'O', 0),   OPTION(params, 'O', 0),
};
#define N_RUN_OPTIONS (int)(sizeof RUN_OPTIONS / sizeof RUN_OPTIONS[0])

/* Fill o from the keywords of a call (no positional arguments); -1 with a TypeError naming
 * an unknown, missing or mistyped option. Optional objects default to None, numbers to 0. */
static int parse_options(const char *what, PyObject *args, PyObject *kwargs, run_options *o)
{
    memset(o, 0, sizeof *o);
    o->progress = o->coulomb = o->params = Py_None;
    if (args != NULL && PyTuple_GET_SIZE(args) > 0) {
        PyErr_Format(PyExc_TypeError, "%s() takes keyword arguments only", what);
        return -1;
    }
    Py_ssize_t given = kwargs != NULL ? PyDict_GET_SIZE(kwargs) : 0, found = 0;
    for (int f = 0; f < N_RUN_OPTIONS; f++) {
        const option_field *d = &RUN_OPTIONS[f];
        PyObject *v = kwargs != NULL ? PyDict_GetItemString(kwargs, d->name) : NULL;
        if (v == NULL) {
            if (d->required) {
                PyErr_Format(PyExc_TypeError, "%s() needs the option %s", what, d->name);
                return -1;
            }
            continue;
        }
        found++;
        char *field = (char *)o + d->offset;
        if (d->kind == 'O') {
            *(PyObject **)field = v;
        } else if (d->kind == 'd') {
            *(double *)field = PyFloat_AsDouble(v);
        } else if (d->kind == 'i') {
            long value = PyLong_AsLong(v);
            if (!PyErr_Occurred() && (value > INT_MAX || value < INT_MIN))
                PyErr_SetString(PyExc_OverflowError, "beyond an int");
            *(int *)field = (int)value;
        } else {
            *(Py_ssize_t *)field = PyNumber_AsSsize_t(v, PyExc_OverflowError);
        }
        if (PyErr_Occurred()) {
            PyErr_Clear();
            PyErr_Format(PyExc_TypeError, "%s(): the option %s must be a number", what,
                         d->name);
            return -1;
        }
    }
    if (found != given) { /* name the one that is not an option */
        PyObject *key, *value;
        Py_ssize_t pos = 0;
        while (PyDict_Next(kwargs, &pos, &key, &value)) {
            const char *s = PyUnicode_AsUTF8(key);
            int known = 0;
            for (int f = 0; s != NULL && f < N_RUN_OPTIONS && !known; f++)
                known = strcmp(s, RUN_OPTIONS[f].name) == 0;
            if (!known) {
                PyErr_Clear();
                PyErr_Format(PyExc_TypeError, "%s() has no option %R", what, key);
                return -1;
            }
        }
    }
    if (o->every < 1)
        o->every = 1;
    return 0;
}

/* Scratch of one run's forces: held forces, Coulomb coefficients and slip modes (n each). */
static int forces_init(forces_t *F, const robomodel_kernels *k, int ny, void **block)
{
    const int n = k->ndof;
    memset(F, 0, sizeof *F);
    *block = calloc((size_t)n, 2 * sizeof(double) + sizeof(int));
    if (*block == NULL)
        return -1;
    F->k = k;
    F->n = n;
    F->ny = ny;
    F->held = *block;
    F->coulomb = F->held + n;
    F->slip = (int *)(F->coulomb + n);
    return 0;
}

/* The joints' Coulomb friction for the stick and slip of the adaptive steps (only where the
 * kernels have friction); keep owns the array. -1 with an exception where it is not n. */
static int coulomb_from(const KernelsObject *self, const run_options *o, PyArrayObject **keep,
                        forces_t *F)
{
    if (o->coulomb == Py_None || o->dt > 0.0 || !self->has_friction)
        return 0;
    const double *c = as_vector(o->coulomb, keep, self->ndof, "coulomb");
    if (c == NULL)
        return -1;
    for (int i = 0; i < self->ndof; i++) {
        F->coulomb[i] = c[i] > 0.0 ? c[i] : 0.0;
        F->modes |= F->coulomb[i] > 0.0;
    }
    return 0;
}

/* The time, state, forces and accelerations of out's rows as four arrays in a dict, with
 * the outcome of the run. */
static PyObject *run_result_dict(const output_t *out, const forces_t *F, const limits_t *L,
                                 const run_result *R)
{
    const int n = out->n, ny = out->ny, row = out->row;
    PyObject *ta = array_from(out->data, out->rows, 1, row, 0);
    PyObject *ya = array_from(out->data, out->rows, ny, row, 1);
    PyObject *qa = array_from(out->data, out->rows, n, row, 1 + ny);
    PyObject *aa = array_from(out->data, out->rows, n, row, 1 + ny + n);
    /* "replace": snprintf may have cut a Python exception's text inside a character */
    PyObject *msg = PyUnicode_DecodeUTF8(F->message, strlen(F->message), "replace");
    if (!(ta && ya && qa && aa && msg)) {
        Py_XDECREF(msg);
        Py_XDECREF(ta);
        Py_XDECREF(ya);
        Py_XDECREF(qa);
        Py_XDECREF(aa);
        return NULL;
    }
    return Py_BuildValue(
        "{s:N,s:N,s:N,s:N,s:i,s:i,s:d,s:d,s:d,s:n,s:n,s:n,s:N,s:d,s:d,s:i,s:i,s:n}", "t", ta,
        "y", ya, "Q", qa, "qdd", aa, "status", R->status, "joint", L->joint, "value", L->value,
        "bound", L->bound, "t_stop", R->t_stop, "steps", (Py_ssize_t)R->steps, "rejected",
        (Py_ssize_t)R->rejected, "nfev", F->nfev, "message", msg, "h", R->h_last,
        "hlamb", R->hlamb, "stiff", R->stiff, "every", R->every, "switches",
        (Py_ssize_t)R->switches);
}

/* integrate(y0, t_eval, t_end, rtol, atol, max_step, first_step, dt, every, force,
 * force_kind, lower, upper, velocity, force_limit[, progress, progress_steps, max_steps,
 * max_samples, coulomb, params]), all by keyword: one run from y0 (q, q', W[, W_f]) over
 * the output times t_eval to t_end, adaptive DOP853 (dt = 0) or RK4 with the forces held
 * over each step dt, stopping at a limit (lower, upper, velocity, force_limit: n each); the
 * step budget (steps tried, accepted or rejected) and the most rows a fixed-step run keeps
 * (it keeps every so many steps to stay within), 0: no bound; coulomb: the joints' Coulomb
 * friction for the stick and slip of the adaptive steps (None: the right-hand side as the
 * kernels give it, sign(q') and all); params: the run-time parameters of this run (None:
 * the binding's, else those set last in this thread). */
static PyObject *py_integrate(KernelsObject *self, PyObject *args, PyObject *kwargs)
{
    const int n = self->ndof, ny = self->ny;
    run_options o;
    if (parse_options("integrate", args, kwargs, &o) < 0)
        return NULL;
    use_values(self);
    if (o.params != Py_None && set_parameters_from(self->k, o.params) < 0)
        return NULL;
    PyArrayObject *keep[8] = {NULL};
    output_t out = output_new(n, ny);
    PyObject *result = NULL;
    void *block = NULL;
    forces_t F;
    if (forces_init(&F, self->k, ny, &block) < 0)
        return PyErr_NoMemory();
    const double *y0 = as_vector(o.y0, &keep[0], ny, "y0");
    if (y0 == NULL)
        goto cleanup;
    npy_intp n_eval = 0;
    const double *t_eval = times_from(o.t_eval, &keep[1], &n_eval);
    if (t_eval == NULL)
        goto cleanup;
    limits_t L;
    if (limits_from(n, ny, o.lower, o.upper, o.velocity, o.force_limit, &keep[2], &L))
        goto cleanup;
    F.mode = o.force_kind;
    if (o.force_kind == FORCE_CONSTANT) {
        F.constant = as_vector(o.force, &keep[6], n, "force");
        if (F.constant == NULL)
            goto cleanup;
    } else if (o.force_kind == FORCE_C) {
        F.cfun = (force_fn)PyCapsule_GetPointer(o.force, "robomodel.force");
        if (F.cfun == NULL)
            goto cleanup;
    } else {
        F.callable = o.force;
    }
    if (coulomb_from(self, &o, &keep[7], &F) < 0)
        goto cleanup;
    run_spec S = {y0, t_eval, n_eval, o.t_end, o.rtol, o.atol, o.max_step, o.first_step, o.dt,
                  o.every, o.progress_steps, o.max_steps, o.max_samples, o.progress};
    run_result R;
    if (integrate_run(&S, &F, &L, &out, &R)) {
        PyErr_NoMemory();
        goto cleanup;
    }
    result = run_result_dict(&out, &F, &L, &R);
cleanup:
    free(out.data);
    free(block);
    for (int k = 0; k < 8; k++)
        Py_XDECREF(keep[k]);
    return result;
}
