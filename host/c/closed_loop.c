/* The closed loop in C: a generated controller step and the plant of sim/plant.py, run after run.
   rmc_loop_config.h (written by host/closedloop.py from the law's contract) names the controller (CTRL),
   encodes its inputs (SET_INPUTS), decodes its command (GET_KAPPA) and numbers the figures (M_*).
   The plant follows sim/plant.py step for step: velocity limit, actuation latency, actuator lag and acceleration
   limit from rest, joint limits, RK4 of the base with the disturbance at the stage times, Simpson for the arm,
   odometry, measurement latency and noise. The disturbance's sinusoids advance by rotation and are recomputed
   every ANCHOR_STEPS control steps; the error measures of sim/metrics.py are summed at every plant sample. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rmc_loop_config.h"  /* the controller's header, the loop's structs and macros */

#define ANCHOR_STEPS 200
#define N_SIN 27
#define PI 3.14159265358979323846

int rmc_fk(const double **arg, double **res, long long *iw, double *w, int mem);

static double wrap(double a) { return a - 2.0 * PI * ceil((a - PI) / (2.0 * PI)); }

static void base_rate(double psi, double u, double v, double r, const double *d, double *k)
{
    double c = cos(psi), s = sin(psi);
    k[0] = c * u - s * v + d[0];
    k[1] = s * u + c * v + d[1];
    k[2] = r + d[2];
}

/* one RK4 step of the base (x, y, psi), disturbance at the step's start, middle and end */
static void rk4_base(double *b, double u, double v, double r, double dt, const double *d0, const double *d1,
                     const double *d2)
{
    double k1[3], k2[3], k3[3], k4[3];
    base_rate(b[2], u, v, r, d0, k1);
    base_rate(b[2] + dt / 2 * k1[2], u, v, r, d1, k2);
    base_rate(b[2] + dt / 2 * k2[2], u, v, r, d1, k3);
    base_rate(b[2] + dt * k3[2], u, v, r, d2, k4);
    for (int i = 0; i < 3; i++) b[i] = b[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

typedef struct {
    const rmc_loop_run *run;
    double s[N_SIN], c[N_SIN], rot_c[N_SIN], rot_s[N_SIN];
} disturbance;

static void dist_anchor(disturbance *d, double t)
{
    for (int i = 0; i < N_SIN; i++) {
        double a = d->run->freq[i] * t + d->run->phase[i];
        d->s[i] = sin(a);
        d->c[i] = cos(a);
    }
}

/* d at the current time into out, then advance by half a plant step */
static void dist_value_and_advance(disturbance *d, double *out)
{
    for (int j = 0; j < 9; j++) {
        double v = d->run->bias[j];
        for (int k = 0; k < 3; k++) v += d->run->amp[3 * j + k] * d->s[3 * j + k];
        out[j] = v;
    }
    for (int i = 0; i < N_SIN; i++) {
        double s = d->s[i] * d->rot_c[i] + d->c[i] * d->rot_s[i];
        d->c[i] = d->c[i] * d->rot_c[i] - d->s[i] * d->rot_s[i];
        d->s[i] = s;
    }
}

typedef struct {
    double sq[6], itae[6], last_tau_e[6], p2, o2, post_p2, post_o2, max_half_p, max_p, max_o, p, o;
    long post_n;
    int finite;
} accum;

static void measure_error(const rmc_loop_config *cfg, accum *a, const double *eta, long k)
{
    double rho[6], e[6], w[64];
    const double *arg[1] = {eta};
    double *res[1] = {rho};
    rmc_fk(arg, res, 0, w, 0);
    const double *rd = cfg->rho_d + 6 * k;
    double tau = k * cfg->dt, p2 = 0, o2 = 0;
    for (int i = 0; i < 6; i++) {
        e[i] = rd[i] - rho[i];
        if (i >= 3) e[i] = wrap(e[i]);
        a->sq[i] += e[i] * e[i];
        a->last_tau_e[i] = tau * fabs(e[i]);
        a->itae[i] += a->last_tau_e[i];
        if (i < 3) p2 += e[i] * e[i]; else o2 += e[i] * e[i];
    }
    double p = sqrt(p2) * 1000.0, o = sqrt(o2);
    a->p2 += p * p;
    a->o2 += o * o;
    if (k >= cfg->post_index) { a->post_p2 += p * p; a->post_o2 += o * o; a->post_n++; }
    if (k >= cfg->half_index && !(p <= a->max_half_p)) a->max_half_p = p;
    if (!(p <= a->max_p)) a->max_p = p;
    if (!(o <= a->max_o)) a->max_o = o;
    if (!isfinite(p) || !isfinite(o)) a->finite = 0;
    a->p = p;
    a->o = o;
}

static double vel_limit(const rmc_loop_config *cfg, double *kappa)
{
    double ratio = 0.0;
    for (int i = 0; i < 10; i++) {
        if (!isfinite(kappa[i])) {
            for (int j = 0; j < 10; j++) kappa[j] = 0.0;
            return 0.0;
        }
        double q = fabs(kappa[i]) / cfg->limits[i];
        if (q > ratio) ratio = q;
    }
    if (ratio <= 1.0) return 1.0;
    for (int i = 0; i < 10; i++) {
        if (cfg->clip) {
            if (kappa[i] > cfg->limits[i]) kappa[i] = cfg->limits[i];
            if (kappa[i] < -cfg->limits[i]) kappa[i] = -cfg->limits[i];
        } else {
            kappa[i] = kappa[i] / ratio;
        }
    }
    return 1.0 / ratio;
}

static void mat3x4(const double *M, const double *x, double *y)
{
    for (int i = 0; i < 3; i++) y[i] = M[4 * i] * x[0] + M[4 * i + 1] * x[1] + M[4 * i + 2] * x[2] + M[4 * i + 3] * x[3];
}

static int run_one(const rmc_loop_config *cfg, const rmc_loop_run *run, const CTRL(state) *state0, double *out,
                   double *eta_log)
{
    const long n_ctrl = cfg->n_ctrl, n_sub = cfg->n_sub, hist_n = cfg->meas_lag + 1;
    const long queue_n = cfg->act_lag / n_sub + 2;
    const double dt = cfg->dt;
    double *hist = malloc(sizeof(double) * 12 * hist_n), *queue = malloc(sizeof(double) * 10 * queue_n);
    if (!hist || !queue) { free(hist); free(queue); return -1; }
    CTRL(state) state = *state0;
    CTRL(input) in;
    CTRL(output) ctl;
    double eta[9], odo[3], velocity[10] = {0}, prev[10] = {0}, active[10] = {0}, kappa[10];
    double d0[9], d1[9], d2[9], peaks[6] = {0};
    long issued = 0, next = 0, limited = 0, unreachable = 0, accel_limited = 0, joint_stops = 0;
    int command_finite = 1;
    accum a;
    memset(&a, 0, sizeof a);
    a.finite = 1;
    disturbance dist;
    dist.run = run;
    for (int i = 0; i < N_SIN; i++) {
        dist.rot_c[i] = cos(run->freq[i] * dt / 2);
        dist.rot_s[i] = sin(run->freq[i] * dt / 2);
    }
    memcpy(eta, run->eta0, sizeof eta);
    memcpy(odo, run->eta0, sizeof odo);
    memcpy(hist, eta, sizeof eta);
    memcpy(hist + 9, odo, sizeof odo);
    measure_error(cfg, &a, eta, 0);
    if (eta_log) memcpy(eta_log, eta, sizeof eta);
    for (long m = 0; m < n_ctrl; m++) {
        const long K = m * n_sub;
        double seen[9];
        const double *h = hist + 12 * ((K - cfg->meas_lag > 0 ? K - cfg->meas_lag : 0) % hist_n);
        memcpy(seen, h, sizeof seen);
        if (cfg->odometry) memcpy(seen, h + 9, 3 * sizeof(double));
        if (run->noise) for (int j = 0; j < 9; j++) seen[j] += run->noise[9 * m + j];
        const double *ref = cfg->ref + 18 * m;
        SET_INPUTS(in, seen, ref);
        uint32_t status = CTRL(step)(&in, &state, &ctl);
        GET_KAPPA(ctl, kappa);
        for (int i = 0; i < 10; i++) {
            if (!isfinite(kappa[i])) command_finite = 0;
            double v = fabs(kappa[i]);
            if (v > peaks[i < 4 ? 0 : 3]) peaks[i < 4 ? 0 : 3] = v;
        }
        double scale = vel_limit(cfg, kappa);
        limited += (scale < 1.0) || (status & RMC_STATUS_LIMITED);
        unreachable += (status & RMC_STATUS_UNREACHABLE) != 0;
        memcpy(queue + 10 * (issued % queue_n), kappa, sizeof kappa);
        issued++;
        if (m % ANCHOR_STEPS == 0) dist_anchor(&dist, cfg->t0 + K * dt);
        for (long j = 0; j < n_sub; j++) {
            const long k = K + j;
            while (next < issued && next * n_sub + cfg->act_lag <= k) {
                memcpy(active, queue + 10 * (next % queue_n), sizeof active);
                next++;
            }
            if (cfg->dynamic) {
                int clipped = 0;
                for (int i = 0; i < 10; i++) {
                    double target = active[i] + (velocity[i] - active[i]) * cfg->keep[i];
                    double change = target - velocity[i];
                    if (change > cfg->max_change[i]) { change = cfg->max_change[i]; clipped = 1; }
                    if (change < -cfg->max_change[i]) { change = -cfg->max_change[i]; clipped = 1; }
                    velocity[i] = velocity[i] + change;
                }
                accel_limited += clipped;
            } else {
                memcpy(velocity, active, sizeof velocity);
            }
            int stopped = 0;
            for (int i = 0; i < 6; i++) {
                if ((eta[3 + i] >= cfg->joint_max[i] && velocity[4 + i] > 0)
                    || (eta[3 + i] <= cfg->joint_min[i] && velocity[4 + i] < 0)) {
                    velocity[4 + i] = 0.0;
                    stopped = 1;
                }
            }
            joint_stops += stopped;
            for (int i = 0; i < 10; i++) {
                double v = fabs(velocity[i]), acc = fabs(velocity[i] - prev[i]) / dt;
                int g = i < 4 ? 1 : 4;
                if (v > peaks[g]) peaks[g] = v;
                if (acc > peaks[g + 1]) peaks[g + 1] = acc;
                prev[i] = velocity[i];
            }
            double ground[4], xi[3];
            for (int i = 0; i < 4; i++) ground[i] = run->ground_speed[i] * velocity[i];
            mat3x4(cfg->wheel_forward, ground, xi);
            dist_value_and_advance(&dist, d0);
            dist_value_and_advance(&dist, d1);
            /* the end value is the next step's start: read it without advancing */
            for (int q = 0; q < 9; q++) {
                double v = run->bias[q];
                for (int r = 0; r < 3; r++) v += run->amp[3 * q + r] * dist.s[3 * q + r];
                d2[q] = v;
            }
            rk4_base(eta, xi[0], xi[1], xi[2], dt, d0, d1, d2);
            for (int i = 0; i < 6; i++) {
                double qdot = run->joint_gain[i] * velocity[4 + i];
                eta[3 + i] += dt * qdot + dt / 6 * (d0[3 + i] + 4 * d1[3 + i] + d2[3 + i]);
                if (eta[3 + i] > cfg->joint_max[i]) eta[3 + i] = cfg->joint_max[i];
                if (eta[3 + i] < cfg->joint_min[i]) eta[3 + i] = cfg->joint_min[i];
            }
            if (cfg->odometry) {
                static const double zero[3] = {0, 0, 0};
                double body[3];
                mat3x4(cfg->odometry_map, velocity, body);
                rk4_base(odo, body[0], body[1], body[2], dt, zero, zero, zero);
            }
            double *slot = hist + 12 * ((k + 1) % hist_n);
            memcpy(slot, eta, sizeof eta);
            memcpy(slot + 9, odo, sizeof odo);
            measure_error(cfg, &a, eta, k + 1);
        }
        if (eta_log) memcpy(eta_log + 9 * (m + 1), eta, sizeof eta);
    }
    const double n = (double)(n_ctrl * n_sub + 1);
    for (int i = 0; i < 6; i++) {
        out[M_RMS + i] = sqrt(a.sq[i] / n) * (i < 3 ? 1000.0 : 1.0);
        /* trapezoid: dt (sum of tau |e| - tau_N |e_N| / 2), as tau_0 = 0 */
        out[M_ITAE + i] = dt * a.itae[i] - dt * a.last_tau_e[i] / 2;
    }
    out[M_RMS_POS_NORM_MM] = sqrt(a.p2 / n);
    out[M_RMS_ORIENT_NORM_RAD] = sqrt(a.o2 / n);
    out[M_POST_TRANSIENT_POS_RMS_MM] = sqrt(a.post_p2 / a.post_n);
    out[M_POST_TRANSIENT_ORIENT_RMS_RAD] = sqrt(a.post_o2 / a.post_n);
    out[M_FINAL_POS_ERR_MM] = a.p;
    out[M_FINAL_ORIENT_ERR_RAD] = a.o;
    out[M_MAX_POS_ERR_MM_LAST_HALF] = a.max_half_p;
    out[M_MAX_POS_ERR_MM] = a.max_p;
    out[M_MAX_ORIENT_ERR_RAD] = a.max_o;
    out[M_LIMITED_STEPS] = limited;
    out[M_UNREACHABLE_STEPS] = unreachable;
    out[M_ACCEL_LIMITED_STEPS] = accel_limited;
    out[M_JOINT_LIMIT_STEPS] = joint_stops;
    out[M_FINITE] = a.finite && command_finite;
    for (int i = 0; i < 6; i++) out[M_PEAKS + i] = peaks[i];
    free(hist);
    free(queue);
    return 0;
}

/* runs[i] -> out + i * M_COUNT (and eta_logs + i * (n_ctrl + 1) * 9 when given) */
int rmc_loop_batch(const rmc_loop_config *cfg, int n, const rmc_loop_run *runs, const CTRL(state) *state0,
                   double *out, double *eta_logs)
{
    for (int i = 0; i < n; i++) {
        double *log = eta_logs ? eta_logs + (long)i * (cfg->n_ctrl + 1) * 9 : 0;
        if (run_one(cfg, &runs[i], state0, out + (long)i * M_COUNT, log)) return -1;
    }
    return 0;
}
