/* robomodel: four states at once. A batch goes LANES states at a time through kernels
 * printed on lanes_t (robomodel.compiled.codegen, `lanes=True`): every operation on a GNU
 * vector of LANES doubles, lane by lane, so each state's results are the scalar kernel's
 * bit for bit (no reassociation, and no fused multiply-add: the AVX2 versions are compiled
 * without FMA). One AVX2 register on x86-64, two NEON ones on arm64.
 * Pasted into csrc/kernels.c and csrc/derivatives.c by their generators. */
#define LANES 4
typedef double lanes_t __attribute__((vector_size(LANES * sizeof(double))));

/* x86-64 with GCC or clang: the lanes kernels are compiled for AVX2 alone
 * (ROBOMODEL_LANES_TARGET), and a batch takes them where the CPU runs AVX2
 * (robomodel_lanes()), the scalar kernels state by state where it does not: one copy of
 * each kernel more, not two (the compile is most of a robot's first build). Elsewhere (arm64:
 * NEON) the lanes kernels are the baseline's, always taken. */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define ROBOMODEL_LANES_TARGET __attribute__((target("avx2")))
__attribute__((unused)) static int robomodel_lanes(void)
{
    static int known = -1;
    if (known < 0) {
        __builtin_cpu_init();
        known = __builtin_cpu_supports("avx2") ? 1 : 0;
    }
    return known;
}
#else
#define ROBOMODEL_LANES_TARGET
__attribute__((unused)) static int robomodel_lanes(void) { return 1; }
#endif

#define ROBOMODEL_LANEWISE static inline __attribute__((always_inline)) lanes_t
ROBOMODEL_LANEWISE lanes_cos(lanes_t x)
{
    for (int k = 0; k < LANES; k++)
        x[k] = cos(x[k]);
    return x;
}
ROBOMODEL_LANEWISE lanes_sin(lanes_t x)
{
    for (int k = 0; k < LANES; k++)
        x[k] = sin(x[k]);
    return x;
}
/* Both of each lane in one go: the compiler makes the two calls one sincos, as it does for
 * the scalar kernels' sin and cos of one joint angle (the same results). */
static inline __attribute__((always_inline)) void lanes_sincos(lanes_t x, lanes_t *s, lanes_t *c)
{
    for (int k = 0; k < LANES; k++) {
        (*s)[k] = sin(x[k]);
        (*c)[k] = cos(x[k]);
    }
}
ROBOMODEL_LANEWISE lanes_sign(lanes_t x)
{
    for (int k = 0; k < LANES; k++)
        x[k] = (double)((x[k] > 0.0) - (x[k] < 0.0));
    return x;
}

/* LANES consecutive states of a batch (n doubles each) as n lanes_t, and back. */
static inline __attribute__((always_inline)) void lanes_gather(const double *states, int n,
                                                               lanes_t *out)
{
    for (int k = 0; k < LANES; k++)
        for (int i = 0; i < n; i++)
            out[i][k] = states[k * n + i];
}
static inline __attribute__((always_inline)) void lanes_scatter(const lanes_t *in, int n,
                                                                double *states)
{
    for (int k = 0; k < LANES; k++)
        for (int i = 0; i < n; i++)
            states[k * n + i] = in[i][k];
}
