/* robomodel compiled model: the generated kernels of one robot and their table.
 *
 * This file is a template: robomodel.compiled.codegen fills in the `@...@` markers (a module
 * name, the number of joints and of run-time parameters, the generated kernels, the table's
 * header and the Cholesky solve) and robomodel.compiled.kernel_cache compiles the result.
 * Nothing here depends on anything but the robot: the bindings, batches and the integrator
 * are the runtime's (csrc/runtime.c, built once per robomodel version), which reads the
 * kernels through the table published as the capsule `kernels`. Arrays are row-major
 * doubles in SI units.
 */
/* The compiles this source is made for: 1, or 2 for a robot with long kernels, whose two
 * halves are compiled at once (with ROBOMODEL_PART 1 and 2) and linked (see
 * robomodel.compiled.kernel_cache.build_module). Without ROBOMODEL_PART a compile builds
 * the whole module. */
#define ROBOMODEL_PARTS @PARTS@
#ifndef ROBOMODEL_PART
#define ROBOMODEL_PART 0
#endif
#define IN_PART(k) (ROBOMODEL_PART == 0 || ROBOMODEL_PART == (k))

#define PY_SSIZE_T_CLEAN
#if IN_PART(1)
#include <Python.h>
#endif
#include <math.h>
#include <string.h>

@KERNEL_TABLE@

#define NDOF @NDOF@

@LANES@

/* ---- run-time parameters ------------------------------------------------------------ */
/* A model compiled with some of its robot's parameters left symbolic reads them here (the
 * kernels' `param[k]`): one build serves every value. One copy per thread, so that batches
 * run in threads at once do not share them. */
#define NPARAM @NPARAM@
#if NPARAM > 0 && ROBOMODEL_PARTS == 1
static __thread double param[NPARAM];
#elif NPARAM > 0 && ROBOMODEL_PART == 2 /* the other part's */
extern __attribute__((visibility("hidden"))) __thread double param[NPARAM];
#elif NPARAM > 0
__attribute__((visibility("hidden"))) __thread double param[NPARAM];
#endif

/* ---- generated kernels ------------------------------------------------------------- */
/* noinline: inlined into one huge caller, the kernels compile to code twice as slow. Those
 * of a module in two parts call each other across them: external and hidden (no PLT). */
#define ROBOMODEL_NOINLINE __attribute__((noinline))
#define ROBOMODEL_KERNEL __attribute__((noinline, visibility("hidden")))
@KERNEL_DEFINES@
@PROTOTYPES@

#if IN_PART(1)
@KERNELS_1@
#endif

#if IN_PART(2)
@KERNELS_2@
#endif

#if IN_PART(1) /* the rest: the table and the module */
#if NPARAM > 0
static void set_parameters(const double *values) { memcpy(param, values, sizeof param); }
static void get_parameters(double *values) { memcpy(values, param, sizeof param); }
#else
static void set_parameters(const double *values) { (void)values; }
static void get_parameters(double *values) { (void)values; }
#endif

/* ---- forward dynamics ---------------------------------------------------------------- */
#ifdef ROBOMODEL_ABA
/* The articulated-body algorithm, generated where it is fewer operations. */
#define FORWARD k_forward

/* q'' of `count` consecutive states, LANES at a time through k_forward_lanes where the CPU
 * runs it (see lanes.h), the rest one by one; the first state where a pivot is not positive
 * (M not positive definite), or -1. */
static long forward_batch(const double *q, const double *qd, const double *tau, double *qdd,
                          long count)
{
    long bad = -1, i = 0;
    if (robomodel_lanes())
        for (; i + LANES <= count; i += LANES) {
            lanes_t x[NDOF], xd[NDOF], f[NDOF], a[NDOF];
            lanes_gather(q + i * NDOF, NDOF, x);
            lanes_gather(qd + i * NDOF, NDOF, xd);
            lanes_gather(tau + i * NDOF, NDOF, f);
            int failed = k_forward_lanes(x, xd, f, a);
            lanes_scatter(a, NDOF, qdd + i * NDOF);
            if (failed && bad < 0)
                bad = i + __builtin_ctz((unsigned)failed);
        }
    for (; i < count; i++)
        if (k_forward(q + i * NDOF, qd + i * NDOF, tau + i * NDOF, qdd + i * NDOF) && bad < 0)
            bad = i;
    return bad;
}
#define FORWARD_BATCH forward_batch
#define BATCH_FLAG KERNELS_HAVE_BATCH
#else
@CHOLESKY@

/* M and h by separate kernels (one fused kernel compiles to much slower code), then
 * q'' = M^-1 (tau - h); 1 where M is not positive definite. */
static int forward_by_cholesky(const double *q, const double *qd, const double *tau,
                               double *qdd)
{
    double M[NDOF * NDOF], h[NDOF];
    k_mass(q, M);
    k_bias(q, qd, h);
    for (int i = 0; i < NDOF; i++)
        qdd[i] = tau[i] - h[i];
    return cholesky_solve(M, qdd, NDOF);
}
#define FORWARD forward_by_cholesky
#define FORWARD_BATCH NULL
#define BATCH_FLAG 0
#endif

#ifdef ROBOMODEL_FRICTION
#define FRICTION k_friction
#define FRICTION_FLAG KERNELS_HAVE_FRICTION
#else
#define FRICTION NULL
#define FRICTION_FLAG 0
#endif

/* ---- the table ----------------------------------------------------------------------- */
static const robomodel_kernels TABLE = {
    ROBOMODEL_KERNEL_TABLE_ABI, NDOF, NPARAM, FRICTION_FLAG | BATCH_FLAG,
    k_mass, k_coriolis, k_gravity, k_bias, FORWARD, FORWARD_BATCH, k_inverse, k_tool,
    k_jacobian, k_jacobian_dot_qd, k_frames, k_potential, FRICTION, set_parameters, get_parameters,
};

static struct PyModuleDef MODULE = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1, NULL};

PyMODINIT_FUNC PyInit_@MODULE@(void)
{
    PyObject *m = PyModule_Create(&MODULE);
    if (m == NULL)
        return NULL;
    PyObject *table = PyCapsule_New((void *)&TABLE, "robomodel.kernels", NULL);
    if (table == NULL || PyModule_AddObject(m, "kernels", table) < 0) {
        Py_XDECREF(table);
        Py_DECREF(m);
        return NULL;
    }
    PyModule_AddIntConstant(m, "NDOF", NDOF);
    PyModule_AddIntConstant(m, "NPARAM", NPARAM);
    return m;
}
#endif /* IN_PART(1) */
