/* robomodel: what a robot's compiled module hands to the runtime, one table of its kernels.
 *
 * A robot's extension module (csrc/kernels.c) holds only its generated kernels and this
 * table, published as the capsule `kernels` (name "robomodel.kernels"); the runtime
 * (csrc/runtime.c, built once per robomodel version) binds it for Python calls, the
 * integrator and batches. Both paste this header in, so the two sides read one layout;
 * `abi` is checked before the table is used. Arrays are row-major doubles in SI units.
 */
#define ROBOMODEL_KERNEL_TABLE_ABI 3

/* The table's flags: `friction` is set (the integrator carries its work W_f); `forward_batch`
 * is set (a batch's forward dynamics goes four states at a time). */
#define KERNELS_HAVE_FRICTION 1
#define KERNELS_HAVE_BATCH 2

typedef struct {
    int abi;    /* ROBOMODEL_KERNEL_TABLE_ABI */
    int ndof;   /* n, the joints */
    int nparam; /* the run-time parameters the kernels read (0: every number folded in) */
    int flags;  /* KERNELS_HAVE_* */
    void (*mass)(const double *q, double *M);                       /* n x n */
    void (*coriolis)(const double *q, const double *qd, double *C); /* n x n */
    void (*gravity)(const double *q, double *g);                    /* n */
    void (*bias)(const double *q, const double *qd, double *h);     /* h = C q' + g + F, n */
    /* q'' = M^-1 (tau - h); 1 where M is not positive definite. */
    int (*forward)(const double *q, const double *qd, const double *tau, double *qdd);
    /* The same for `count` consecutive states (n doubles each): the first state where M is
     * not positive definite, or -1. */
    long (*forward_batch)(const double *q, const double *qd, const double *tau, double *qdd,
                          long count);
    void (*inverse)(const double *q, const double *qd, const double *qdd, double *tau); /* n */
    void (*tool)(const double *q, double *p);     /* the gripper point in O_0, 3, m */
    void (*jacobian)(const double *q, double *J); /* 6 x n */
    /* J' q', the tool point's acceleration (m/s^2) and the last link's angular one (rad/s^2)
     * in O_0 at q'' = 0 without gravity, the Jacobian's rows: 6 */
    void (*jacobian_dot_qd)(const double *q, const double *qd, double *a);
    void (*frames)(const double *q, double *A);   /* n x 4 x 4 */
    void (*potential)(const double *q, double *P); /* 1, J */
    void (*friction)(const double *qd, double *F); /* n; NULL without KERNELS_HAVE_FRICTION */
    /* This thread's run-time parameters (nparam values); no-ops where nparam is 0. */
    void (*set_parameters)(const double *values);
    void (*get_parameters)(double *values);
} robomodel_kernels;
