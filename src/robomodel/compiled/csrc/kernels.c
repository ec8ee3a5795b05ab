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
#define FORWARD_PAIR k_forward_pair
#define PAIR_FLAG KERNELS_HAVE_PAIR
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
#define FORWARD_PAIR NULL
#define PAIR_FLAG 0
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
    ROBOMODEL_KERNEL_TABLE_ABI, NDOF, NPARAM, FRICTION_FLAG | PAIR_FLAG,
    k_mass, k_coriolis, k_gravity, k_bias, FORWARD, FORWARD_PAIR, k_inverse, k_tool,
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
