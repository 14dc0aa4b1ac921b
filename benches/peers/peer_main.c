/* The peer's C loop: PEER_STEPS calls of the CasADi-generated RK4 step (peer_step.c), the
 * plant phase and the disturbance switch chosen per step as ttwr's plant context does (a
 * switch is in force from the first step starting at or after its time). Usage:
 *   peer RUNS
 * runs the loop once untimed (its final state is printed) and then RUNS timed times, and
 * prints {"final": [q, nu, gamma_hat], "times_s": [...]} with %.17g. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "peer_config.h"
#include "peer_step.h"

static casadi_int iw[PEER_SZ_IW > 0 ? PEER_SZ_IW : 1];
static casadi_real w[PEER_SZ_W > 0 ? PEER_SZ_W : 1];

/* The phase in force for the step starting at t0_s: the last one whose start is <= t0 + tol. */
static int phase_at(double t0_s) {
    int phase = 0;
    for (int i = 1; i < PEER_N_PHASES; ++i) {
        if (PEER_PHASE_START_S[i] <= t0_s + PEER_SWITCH_TOLERANCE_S) phase = i;
    }
    return phase;
}

#if PEER_DOMAIN_CHECKS
/* Where ttwr's run would have stopped: a stage outside the kinematic law's domain, or a state
 * beyond the divergence limits or not finite (fmax ignores NaN, hence the explicit test). */
static void check_step(long k, double worst, const double x_next[PEER_STATE_SIZE]) {
    int finite = 1;
    for (int i = 0; i < PEER_STATE_SIZE; ++i) finite &= isfinite(x_next[i]) != 0;
    if (!(worst <= 0.0) || !finite) {
        fprintf(stderr, "peer (%s): step %ld leaves the domain or diverges (excess %g)\n", PEER_NAME,
                k, worst);
        exit(1);
    }
}
#endif

static void run(double x[PEER_STATE_SIZE]) {
    double x_next[PEER_STATE_SIZE];
    double worst = 0.0;
    const casadi_real *arg[PEER_SZ_ARG > 5 ? PEER_SZ_ARG : 5];
    casadi_real *res[PEER_SZ_RES > 2 ? PEER_SZ_RES : 2];
    memcpy(x, PEER_X0, sizeof PEER_X0);
    for (long k = 0; k < PEER_STEPS; ++k) {
        /* t_k = k*dt, a product as in ttwr (no accumulated rounding). */
        double t0 = (double)k * PEER_DT_S;
        double t1 = (double)(k + 1) * PEER_DT_S;
        arg[0] = x;
        arg[1] = &t0;
        arg[2] = &t1;
        arg[3] = PEER_PHASE_PARAMS[phase_at(t0)]; /* unused where the plant is constant */
        arg[4] = PEER_CONTROLLER_PARAMS;           /* unused unless PEER_CONTROLLER_PARAMS_INPUT */
        res[0] = x_next;
        res[1] = &worst; /* written only with PEER_DOMAIN_CHECKS */
#if PEER_HAS_DISTURBANCE
        if (PEER_DISTURBANCE_ONSET_S <= t0 + PEER_SWITCH_TOLERANCE_S) {
            peer_step_on(arg, res, iw, w, 0);
        } else {
            peer_step_off(arg, res, iw, w, 0);
        }
#else
        peer_step_off(arg, res, iw, w, 0);
#endif
#if PEER_DOMAIN_CHECKS
        check_step(k, worst, x_next);
#endif
        memcpy(x, x_next, sizeof x_next);
    }
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv) {
    char *end = NULL;
    long runs = argc == 2 ? strtol(argv[1], &end, 10) : -1;
    if (argc != 2 || *end != '\0' || runs < 0) {
        fprintf(stderr, "peer (%s): usage: peer RUNS (RUNS: a non-negative integer)\n", PEER_NAME);
        return 2;
    }
    double x[PEER_STATE_SIZE];
    run(x);
    printf("{\"final\": [");
    for (int i = 0; i < PEER_STATE_SIZE; ++i) printf("%s%.17g", i ? ", " : "", x[i]);
    printf("], \"times_s\": [");
    for (long r = 0; r < runs; ++r) {
        double start = now_s();
        run(x);
        printf("%s%.17g", r ? ", " : "", now_s() - start);
    }
    printf("]}\n");
    return 0;
}
