/*
 * The learning loop of subgoal_rl (learner.run_trial / fast.run_trial) in plain C, for the
 * benchmark only: the same arithmetic in the same order (splitmix64, softmax with the C
 * library's exp, Q and Q_i updates, the control of Fig. 3 with I-3..I-6, the greedy rollout
 * with loop detection), so that its speed is a fair yardstick for the compiled engine and its
 * tables can be checked bit for bit against the engines'.
 *
 * Build (subgoal_rl/benchmark/c_loop.py does it in a temporary directory):
 *     gcc -O2 -std=c11 -o trial_loop trial_loop.c -lm
 * Usage:
 *     trial_loop INPUT [REPEATS]
 * INPUT is written by subgoal_rl/benchmark/c_loop.py (write_c_input): little-endian int64
 * header
 *     n_states n_actions n start optimal_length max_steps episodes max_episodes seed
 *     softmax update_c update_d controlled ds_len
 * then float64 alpha gamma temperature beta epsilon, float64 delta[n], int64 keys[n],
 * int64 order[n], int64 ds_ptr[n+1], int64 ds_idx[ds_len], int64 next[S*A], float64 reward[S*A],
 * uint8 terminal[S*A], int64 picked[S*A].
 * Output: one JSON line per repeat (the trial is re-run from scratch each time): steps,
 * episodes, first_arrival, first_optimal, seconds and cpu_seconds (the trial loop alone:
 * CLOCK_MONOTONIC and CLOCK_PROCESS_CPUTIME_ID), and FNV-1a 64 hashes of the bytes of q, q_sub, c, d and the greedy lengths.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const double TINY = 2.2250738585072014e-308;

typedef struct {
    int64_t S, A, n, start, optimal, max_steps, episodes, max_episodes;
    uint64_t seed;
    int64_t softmax, update_c, update_d, controlled, ds_len;
    double alpha, gamma, temperature, beta, epsilon;
    double *delta;
    int64_t *keys, *order, *ds_ptr, *ds_idx, *next, *picked;
    double *reward;
    uint8_t *terminal;
} Problem;

static void *read_block(FILE *f, size_t size, size_t count) {
    void *p = malloc(size * (count ? count : 1));
    if (!p || fread(p, size, count, f) != count) {
        fprintf(stderr, "trial_loop: short input\n");
        exit(2);
    }
    return p;
}

static uint64_t fnv1a(const void *data, size_t len, uint64_t h) {
    const unsigned char *p = data;
    for (size_t k = 0; k < len; k++) {
        h ^= p[k];
        h *= 0x100000001B3ULL;
    }
    return h;
}

static inline double next_uniform(uint64_t *state) {
    uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return (double)(z >> 11) * 0x1.0p-53;
}

static inline void composite(double *v, const double *q, const double *q_sub, const double *w,
                             int64_t n, int64_t S, int64_t A, int64_t s) {
    for (int64_t a = 0; a < A; a++) v[a] = q[s * A + a];
    for (int64_t i = 0; i < n; i++) {
        double wi = w[i];
        if (wi != 0.0) {
            const double *row = q_sub + (i * S + s) * A;
            for (int64_t a = 0; a < A; a++) v[a] += wi * row[a];
        }
    }
}

static inline int64_t argmax(const double *v, int64_t A) {
    int64_t best = 0;
    for (int64_t a = 1; a < A; a++)
        if (v[a] > v[best]) best = a;
    return best;
}

static inline double row_max(const double *row, int64_t A) {
    double m = row[0];
    for (int64_t b = 1; b < A; b++)
        if (row[b] > m) m = row[b];
    return m;
}

static inline int64_t softmax_draw(const double *v, double *wt, int64_t A, double T, double u) {
    double m = v[0];
    for (int64_t a = 1; a < A; a++)
        if (v[a] > m) m = v[a];
    double total = 0.0;
    for (int64_t a = 0; a < A; a++) {
        wt[a] = v[a] == m ? 1.0 : exp((v[a] - m) / T);
        total += wt[a];
    }
    double threshold = u * total, acc = 0.0;
    for (int64_t a = 0; a < A; a++) {
        acc += wt[a];
        if (threshold < acc) return a;
    }
    return A - 1;
}

static void control(const Problem *P, int64_t s, const double *q, const double *q_sub, double *c,
                    double *d, double *w, double *qt) {
    int64_t A = P->A, S = P->S;
    for (int64_t k = 0; k < P->n; k++) {
        int64_t i = P->order[k];
        const double *qi = q_sub + (i * S + s) * A;
        if (!(row_max(qi, A) > 0.0)) continue;
        for (int64_t a = 0; a < A; a++) qt[a] = q[s * A + a];
        for (int64_t p = P->ds_ptr[i]; p < P->ds_ptr[i + 1]; p++) {
            int64_t j = P->ds_idx[p];
            double wj = w[j];
            if (wj != 0.0) {
                const double *row = q_sub + (j * S + s) * A;
                for (int64_t a = 0; a < A; a++) qt[a] += wj * row[a];
            }
        }
        int64_t star = argmax(qt, A);
        if (!(qt[star] > 0.0)) continue;
        double qi_star = qi[star], m = INFINITY;
        int harmful = 0;
        for (int64_t a = 0; a < A; a++) {
            if (qi[a] > qi_star) {
                harmful = 1;
                double ratio = (qt[star] - qt[a]) / (qi[a] - qi_star);
                if (ratio < m) m = ratio;
            }
        }
        if (!harmful) {
            if (P->update_c) {
                double ci = P->beta * c[i];
                c[i] = ci < TINY ? 0.0 : ci;
                w[i] = c[i] * d[i];
            }
        } else if (P->update_d) {
            double dc = (c[i] == 0.0 || isinf(m)) ? INFINITY : m / c[i];
            if (d[i] > dc) {
                double di = (1.0 - P->delta[i]) * d[i] + P->delta[i] * dc;
                di = di > d[i] ? d[i] : (di < dc ? dc : di);
                d[i] = di < TINY ? 0.0 : di;
                w[i] = c[i] * d[i];
            }
        }
    }
}

static int64_t greedy_length(const Problem *P, const double *q, const double *q_sub,
                             const double *w, int64_t *seen, int64_t mark, double *v) {
    int64_t s = P->start, A = P->A;
    seen[s] = mark;
    for (int64_t t = 1; t <= P->max_steps; t++) {
        composite(v, q, q_sub, w, P->n, P->S, A, s);
        int64_t a = argmax(v, A);
        if (P->terminal[s * A + a]) return t;
        s = P->next[s * A + a];
        if (seen[s] == mark) return -1;
        seen[s] = mark;
    }
    return -1;
}

static void run(const Problem *P) {
    int64_t S = P->S, A = P->A, n = P->n;
    double *q = calloc((size_t)(S * A), sizeof(double));
    double *q_sub = calloc((size_t)(n * S * A) + 1, sizeof(double));
    double *c = malloc(sizeof(double) * (size_t)(n + 1)), *d = malloc(sizeof(double) * (size_t)(n + 1));
    double *w = malloc(sizeof(double) * (size_t)(n + 1));
    double *v = malloc(sizeof(double) * (size_t)A), *scratch = malloc(sizeof(double) * (size_t)A);
    int64_t *seen = calloc((size_t)S, sizeof(int64_t));
    int64_t *lengths = malloc(sizeof(int64_t) * (size_t)P->max_episodes);
    for (int64_t i = 0; i < n; i++) c[i] = d[i] = w[i] = 1.0;
    uint64_t state = P->seed;
    int64_t episode = 0, steps = 0, first_arrival = -1, first_optimal = -1;
    struct timespec t0, t1, c0, c1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
    while (episode < P->episodes || (first_optimal < 0 && episode < P->max_episodes)) {
        int64_t s = P->start;
        for (int64_t t = 0; t < P->max_steps; t++) {
            composite(v, q, q_sub, w, n, S, A, s);
            double u = next_uniform(&state);
            int64_t a;
            if (P->softmax) {
                a = softmax_draw(v, scratch, A, P->temperature, u);
            } else if (u < P->epsilon) {
                a = (int64_t)(u / P->epsilon * (double)A);
                if (a > A - 1) a = A - 1;
            } else {
                a = argmax(v, A);
            }
            int64_t sa = s * A + a, s2 = P->next[sa], key = P->picked[sa];
            int done = P->terminal[sa];
            double target = done ? P->reward[sa] : P->reward[sa] + P->gamma * row_max(q + s2 * A, A);
            q[sa] = q[sa] + P->alpha * (target - q[sa]);
            for (int64_t i = 0; i < n; i++) {
                double r = key == P->keys[i] ? 1.0 : 0.0;
                double *qi = q_sub + i * S * A;
                target = done ? r : r + P->gamma * row_max(qi + s2 * A, A);
                qi[sa] = qi[sa] + P->alpha * (target - qi[sa]);
            }
            if (P->controlled) control(P, s, q, q_sub, c, d, w, scratch);
            steps++;
            s = s2;
            if (done) break;
        }
        episode++;
        int64_t length = greedy_length(P, q, q_sub, w, seen, episode, v);
        lengths[episode - 1] = length;
        if (length >= 0 && first_arrival < 0) first_arrival = episode;
        if (length == P->optimal && first_optimal < 0) first_optimal = episode;
    }
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double seconds = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    double cpu = (double)(c1.tv_sec - c0.tv_sec) + 1e-9 * (double)(c1.tv_nsec - c0.tv_nsec);
    const uint64_t basis = 0xCBF29CE484222325ULL;
    printf("{\"steps\": %lld, \"episodes\": %lld, \"first_arrival\": %lld, "
           "\"first_optimal\": %lld, \"seconds\": %.9f, \"cpu_seconds\": %.9f, "
           "\"q\": \"%016llx\", "
           "\"q_sub\": \"%016llx\", \"c\": \"%016llx\", \"d\": \"%016llx\", "
           "\"lengths\": \"%016llx\"}\n",
           (long long)steps, (long long)episode, (long long)first_arrival,
           (long long)first_optimal, seconds, cpu,
           (unsigned long long)fnv1a(q, sizeof(double) * (size_t)(S * A), basis),
           (unsigned long long)fnv1a(q_sub, sizeof(double) * (size_t)(n * S * A), basis),
           (unsigned long long)fnv1a(c, sizeof(double) * (size_t)n, basis),
           (unsigned long long)fnv1a(d, sizeof(double) * (size_t)n, basis),
           (unsigned long long)fnv1a(lengths, sizeof(int64_t) * (size_t)episode, basis));
    free(q); free(q_sub); free(c); free(d); free(w); free(v); free(scratch); free(seen);
    free(lengths);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: trial_loop INPUT [REPEATS]\n");
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) {
        perror(argv[1]);
        return 2;
    }
    int64_t *h = read_block(f, sizeof(int64_t), 14);
    Problem P;
    P.S = h[0]; P.A = h[1]; P.n = h[2]; P.start = h[3]; P.optimal = h[4]; P.max_steps = h[5];
    P.episodes = h[6]; P.max_episodes = h[7]; P.seed = (uint64_t)h[8]; P.softmax = h[9];
    P.update_c = h[10]; P.update_d = h[11]; P.controlled = h[12]; P.ds_len = h[13];
    double *fp = read_block(f, sizeof(double), 5);
    P.alpha = fp[0]; P.gamma = fp[1]; P.temperature = fp[2]; P.beta = fp[3]; P.epsilon = fp[4];
    size_t n = (size_t)P.n, SA = (size_t)(P.S * P.A);
    P.delta = read_block(f, sizeof(double), n);
    P.keys = read_block(f, sizeof(int64_t), n);
    P.order = read_block(f, sizeof(int64_t), n);
    P.ds_ptr = read_block(f, sizeof(int64_t), n + 1);
    P.ds_idx = read_block(f, sizeof(int64_t), (size_t)P.ds_len);
    P.next = read_block(f, sizeof(int64_t), SA);
    P.reward = read_block(f, sizeof(double), SA);
    P.terminal = read_block(f, sizeof(uint8_t), SA);
    P.picked = read_block(f, sizeof(int64_t), SA);
    fclose(f);
    int repeats = argc > 2 ? atoi(argv[2]) : 1;
    for (int r = 0; r < repeats; r++) run(&P);
    return 0;
}
