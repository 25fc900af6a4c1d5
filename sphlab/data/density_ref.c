/* The tuned C reference of `sphlab bench`: 2-D summation density with the M4 kernel.

   rho_a = sum_b m_b W(|r_a - r_b|, h), self term included (b = a gives W(0, h)), with
   W(r, h) = sigma / h^2 w(r / h), sigma = 10 / (7 pi), written without branches as
   w(q) = 1/4 max(2 - q, 0)^3 - max(1 - q, 0)^3 (equal to the M4 spline, Monaghan & Lattanzio
   1985, on every interval: on q < 1 the two cubes expand to 1 - 3/2 q^2 + 3/4 q^3).

   Open domain. Neighbour search: a counting sort of the particles into square cells of side
   2h (the support), numbered row by row along x, so that the three cells of a row of the 3x3
   stencil are one contiguous run of the sorted arrays. The three runs are copied into one
   buffer per cell, so the inner loop is a single long stride-1 loop over candidates that
   `omp simd` vectorises (sqrt, max, fma); out-of-support candidates contribute w = 0 instead
   of taking a branch.

   Built by sphlab.bench at run time as a shared library:
     cc -O3 -march=native -fno-math-errno -fno-trapping-math -ffp-contract=off -fopenmp-simd \
        -shared -fPIC density_ref.c
   (numba's FP semantics: gcc vectorises the kernel only without trapping math)
   and called through ctypes on the very particle arrays sphlab is timed on (one thread).
   step_ref.c (the whole-step references) #includes this file for its grid, timer and median.
*/
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define SIGMA_M4 (10.0 / (7.0 * M_PI))

typedef struct {
    int64_t n, ncx, ncy;
    double h, x0, y0, inv_w;
    int64_t *start;   /* ncx * ncy + 1 offsets into the sorted arrays */
    int64_t *perm;    /* sorted slot -> original index */
    int64_t *cell;    /* original index -> cell */
    double *xs, *ys, *ms, *rhos;
    double *buf;      /* candidate buffer of grid_density: 3 * cap doubles */
    int64_t cap;
} Grid;

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int grid_alloc(Grid *g, int64_t n, const double *x, const double *y, double h) {
    double xmin = x[0], xmax = x[0], ymin = y[0], ymax = y[0];
    for (int64_t i = 1; i < n; i++) {
        xmin = fmin(xmin, x[i]); xmax = fmax(xmax, x[i]);
        ymin = fmin(ymin, y[i]); ymax = fmax(ymax, y[i]);
    }
    g->n = n; g->h = h; g->x0 = xmin; g->y0 = ymin; g->inv_w = 1.0 / (2.0 * h);
    g->ncx = (int64_t)((xmax - xmin) * g->inv_w) + 1;
    g->ncy = (int64_t)((ymax - ymin) * g->inv_w) + 1;
    g->start = malloc((g->ncx * g->ncy + 1) * sizeof(int64_t));
    g->perm = malloc(n * sizeof(int64_t));
    g->cell = malloc(n * sizeof(int64_t));
    g->xs = malloc(n * sizeof(double)); g->ys = malloc(n * sizeof(double));
    g->ms = malloc(n * sizeof(double)); g->rhos = malloc(n * sizeof(double));
    g->buf = NULL; g->cap = 0;
    return g->start && g->perm && g->cell && g->xs && g->ys && g->ms && g->rhos ? 0 : -1;
}

static void grid_free(Grid *g) {
    free(g->start); free(g->perm); free(g->cell);
    free(g->xs); free(g->ys); free(g->ms); free(g->rhos); free(g->buf);
}

/* Neighbour search: bin, counting sort, gather positions and masses in cell order. */
static void grid_sort(Grid *g, const double *x, const double *y, const double *m) {
    const int64_t n = g->n, nc = g->ncx * g->ncy;
    memset(g->start, 0, (nc + 1) * sizeof(int64_t));
    for (int64_t i = 0; i < n; i++) {
        int64_t cx = (int64_t)((x[i] - g->x0) * g->inv_w);
        int64_t cy = (int64_t)((y[i] - g->y0) * g->inv_w);
        int64_t c = cy * g->ncx + cx;
        g->cell[i] = c;
        g->start[c + 1]++;
    }
    for (int64_t c = 0; c < nc; c++) g->start[c + 1] += g->start[c];
    for (int64_t i = 0; i < n; i++) {
        int64_t s = g->start[g->cell[i]]++;   /* start[c] becomes the end of cell c ... */
        g->perm[s] = i;
    }
    for (int64_t c = nc; c > 0; c--) g->start[c] = g->start[c - 1];  /* ... shift back */
    g->start[0] = 0;
    for (int64_t s = 0; s < n; s++) {
        int64_t i = g->perm[s];
        g->xs[s] = x[i]; g->ys[s] = y[i]; g->ms[s] = m[i];
    }
}

/* Gather the candidates of cell (cx, cy) -- the three runs of its 3x3 stencil -- into one
   contiguous buffer, so that the simd loop over them is long (about 36 (h/dx)^2) and has
   one remainder instead of three. Returns the count. */
static int64_t gather(const Grid *g, int64_t cx, int64_t cy, double *bx, double *by, double *bm) {
    const int64_t ncx = g->ncx;
    const int64_t lo = cx > 0 ? cx - 1 : 0, hi = cx < ncx - 1 ? cx + 1 : ncx - 1;
    int64_t k = 0;
    for (int64_t ry = (cy > 0 ? cy - 1 : 0); ry <= (cy < g->ncy - 1 ? cy + 1 : cy); ry++)
        for (int64_t b = g->start[ry * ncx + lo]; b < g->start[ry * ncx + hi + 1]; b++) {
            bx[k] = g->xs[b]; by[k] = g->ys[b]; bm[k] = g->ms[b]; k++;
        }
    return k;
}

/* The density pass over the sorted arrays (the "density only" workload). The clamps are
   written as comparisons, not fmax: fmax's NaN rule keeps gcc from vectorising the loop. */
static int grid_density(Grid *g) {
    const double inv_h = 1.0 / g->h, norm = SIGMA_M4 * inv_h * inv_h;
    int64_t most = 0;  /* the largest stencil, to size the buffer once */
    for (int64_t c = 0; c < g->ncx * g->ncy; c++)
        most = g->start[c + 1] - g->start[c] > most ? g->start[c + 1] - g->start[c] : most;
    if (9 * most + 1 > g->cap) {
        free(g->buf);
        g->cap = 9 * most + 1;
        g->buf = malloc(3 * g->cap * sizeof(double));
        if (!g->buf) return -1;
    }
    double *restrict bx = g->buf, *restrict by = bx + g->cap, *restrict bm = by + g->cap;
    for (int64_t cy = 0; cy < g->ncy; cy++)
        for (int64_t cx = 0; cx < g->ncx; cx++) {
            const int64_t c = cy * g->ncx + cx;
            if (g->start[c] == g->start[c + 1]) continue;
            const int64_t k = gather(g, cx, cy, bx, by, bm);
            for (int64_t a = g->start[c]; a < g->start[c + 1]; a++) {
                const double xa = g->xs[a], ya = g->ys[a];
                double s = 0.0;
#pragma omp simd reduction(+ : s)
                for (int64_t b = 0; b < k; b++) {
                    const double dx = xa - bx[b], dy = ya - by[b];
                    const double q = sqrt(dx * dx + dy * dy) * inv_h;
                    double t2 = 2.0 - q, t1 = 1.0 - q;
                    t2 = t2 > 0.0 ? t2 : 0.0;
                    t1 = t1 > 0.0 ? t1 : 0.0;
                    s += bm[b] * (0.25 * t2 * t2 * t2 - t1 * t1 * t1);
                }
                g->rhos[a] = norm * s;
            }
        }
    return 0;
}

static void grid_scatter(const Grid *g, double *rho) {
    for (int64_t s = 0; s < g->n; s++) rho[g->perm[s]] = g->rhos[s];
}

/* Ordered pairs (a, b) with |r_ab| < 2h, the pair a = a included (not timed). */
static int64_t grid_pairs(Grid *g) {
    const double r2max = 4.0 * g->h * g->h;
    double *bx = g->buf, *by = bx + g->cap, *bm = by + g->cap;  /* sized by grid_density */
    int64_t pairs = 0;
    for (int64_t cy = 0; cy < g->ncy; cy++)
        for (int64_t cx = 0; cx < g->ncx; cx++) {
            const int64_t c = cy * g->ncx + cx, k = gather(g, cx, cy, bx, by, bm);
            for (int64_t a = g->start[c]; a < g->start[c + 1]; a++)
                for (int64_t b = 0; b < k; b++) {
                    double dx = g->xs[a] - bx[b], dy = g->ys[a] - by[b];
                    pairs += dx * dx + dy * dy < r2max;
                }
        }
    return pairs;
}

static int cmp_double(const void *a, const void *b) {
    double u = *(const double *)a, v = *(const double *)b;
    return (u > v) - (u < v);
}

static double median(double *t, int k) {
    qsort(t, k, sizeof(double), cmp_double);
    return k % 2 ? t[k / 2] : 0.5 * (t[k / 2 - 1] + t[k / 2]);
}

/* Run the workload `reps` times each way; out[0] = median seconds of neighbour search +
   density, out[1] = median seconds of density only (sorted arrays reused), out[2] = pairs.
   rho receives the densities in the caller's particle order. Returns 0, or -1 on no memory. */
int density_ref(int64_t n, const double *x, const double *y, const double *m, double h,
                int reps, double *rho, double *out) {
    Grid g;
    if (n <= 0 || reps <= 0) return -1;
    if (grid_alloc(&g, n, x, y, h)) { grid_free(&g); return -1; }  /* free(NULL) is a no-op */
    double *t = malloc(reps * sizeof(double));
    if (!t) { grid_free(&g); return -1; }
    /* One untimed run first: the page faults of fresh buffers are not the workload. */
    grid_sort(&g, x, y, m);
    int fail = grid_density(&g);
    for (int r = 0; r < reps && !fail; r++) {
        double t0 = now();
        grid_sort(&g, x, y, m);
        fail = grid_density(&g);
        grid_scatter(&g, rho);
        t[r] = now() - t0;
    }
    out[0] = median(t, reps);
    for (int r = 0; r < reps && !fail; r++) {
        double t0 = now();
        grid_density(&g);  /* the buffer is sized: cannot fail now */
        t[r] = now() - t0;
    }
    out[1] = median(t, reps);
    out[2] = fail ? 0.0 : (double)grid_pairs(&g);
    free(t);
    grid_free(&g);
    return fail ? -1 : 0;
}
