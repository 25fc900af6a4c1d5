/* The tuned C references of `sphlab bench` for whole steps: one corrector iteration of density
   homogenisation (corrector_ref) and one WCSPH step (wcsph_ref), 2-D, M4 kernel, fluid
   particles only, in a periodic box or open, on the particle arrays sphlab is timed on (one
   thread).

   corrector_ref, Fukunishi et al. 2019, Eq. 1 and 3-5, as sphlab's corrector_iterations:
     x* = x + dt v;  rho*_a = sum_b m_b W(|r*_ab|, h) (self included);
     pt_a = (rho*_a - rho0) / rho*_a^2;  v_a += -C sum_b m_b (pt_a + pt_b) grad_a W(r*_ab, h).
   wcsph_ref, as sphlab.schemes.wcsph with its defaults (continuity density with delta-SPH,
   Tait, kick-drift-kick with the acceleration of the step's end kept for the next step):
     v += dt/2 a;  rho += dt R(x + dt/2 v, v);  x += dt v;  v += dt/2 a(x, rho, v), with
     R_a = sum_b m_b (v_a - v_b) . grad_a W_ab
           + dhc sum_b (m_b / rho_b) 2 (rho_a - rho_b) r_ab . grad_a W_ab / (|r_ab|^2 + eta_d^2),
     p = rho0 c^2 / gamma [(rho / rho0)^gamma - 1] + p_bg, and
     a_a = -sum_b m_b (p_a / rho_a^2 + p_b / rho_b^2) grad_a W_ab
           + sum_b m_b nu (rho_a + rho_b) / (rho_a rho_b) r_ab . grad_a W_ab / (|r_ab|^2 + eta^2)
             (v_a - v_b)                                    (Morris, Fox & Zhu 1997).

   The kernel is density_ref.c's branchless M4, and grad_a W_ab = sigma / h^4 w'(q) / q r_ab
   with w'(q) = 3 max(1 - q, 0)^2 - 3/4 max(2 - q, 0)^2, 0 at q = 0 (a select, not a branch).

   Neighbours as sphlab keeps them: a list built once at the reference positions with the
   cutoff 2h + skin (self excluded), valid while no particle has moved more than skin / 2;
   each call reports the largest shift. It is built from density_ref.c's counting sort into
   cells of side 2h + skin, so the particles are stored in cell order and each row (CSR, int32
   indices, cell order) gathers from nearby memory. A periodic axis is made of ghosts, images
   of the particles within the cutoff of a face (sphlab takes the minimum image of every pair
   instead): a ghost has no row, and takes its source's values after each sweep that changes
   what a neighbour reads (positions, velocities, rho, pt). Building the list is not timed:
   sphlab's timed iterations and steps reuse theirs too. Every pass gathers per particle (no
   scatter, no atomics), so the sums are the same on every run. Tuned as C would be written,
   beyond what sphlab's separate passes do: pt in the density loop, v += dv in the correction
   loop, the pressure force and the viscosity in one pair loop (one kernel gradient per pair),
   the new continuity density written beside the old.

   Built by sphlab.bench with density_ref.c's flags (numba's FP semantics) into its own library;
   one translation unit, so density_ref.c's grid and timers stay static.
*/
#include "density_ref.c"

typedef struct {
    Grid g;          /* the particles and their ghosts in cells of side 2h + skin: cell order */
    int64_t n;       /* the caller's particles; g.n - n are ghosts */
    int64_t *orig;   /* slot -> the caller's particle (a ghost: its source) */
    int64_t *off;    /* g.n + 1 row offsets (a ghost's row is empty) */
    int32_t *nb;     /* the rows' neighbours, slots */
    int64_t ng, *gs, *gsrc;  /* ghost slots and their sources' slots */
    double *gdx, *gdy;       /* a ghost's offset from its source (+-the period) */
    double h, cut;
} Rows;

static void rows_free(Rows *r) {
    grid_free(&r->g);
    free(r->orig); free(r->off); free(r->nb); free(r->gs); free(r->gsrc); free(r->gdx);
    free(r->gdy);
}

/* The images of a particle at (x, y) within cut of a periodic box's faces (box = x0, y0, Lx, Ly;
   L = 0: an open axis), at most 3; (dx, dy) receive their offsets. A period is at least 2 cut
   (sphlab asks the same of a periodic scene), so one image per axis is enough. */
static int images(double x, double y, const double *box, double cut, double *dx, double *dy) {
    double ox[2] = {0.0, 0.0}, oy[2] = {0.0, 0.0};
    int nx = 1, ny = 1, k = 0;
    if (box[2] > 0.0 && x < box[0] + cut) ox[nx++] = box[2];
    else if (box[2] > 0.0 && x >= box[0] + box[2] - cut) ox[nx++] = -box[2];
    if (box[3] > 0.0 && y < box[1] + cut) oy[ny++] = box[3];
    else if (box[3] > 0.0 && y >= box[1] + box[3] - cut) oy[ny++] = -box[3];
    for (int i = 0; i < nx; i++)
        for (int j = 0; j < ny; j++)
            if (i || j) { dx[k] = ox[i]; dy[k] = oy[j]; k++; }
    return k;
}

/* Slot a's neighbours within sqrt(c2) in the 3x3 stencil of its cell (cx, cy), in slot order:
   how many, written to nb unless it is NULL. */
static int64_t row(const Grid *g, int64_t a, int64_t cx, int64_t cy, double c2, int32_t *nb) {
    const int64_t ncx = g->ncx, lo = cx > 0 ? cx - 1 : 0, hi = cx < ncx - 1 ? cx + 1 : ncx - 1;
    int64_t k = 0;
    for (int64_t ry = (cy > 0 ? cy - 1 : 0); ry <= (cy < g->ncy - 1 ? cy + 1 : cy); ry++)
        for (int64_t b = g->start[ry * ncx + lo]; b < g->start[ry * ncx + hi + 1]; b++) {
            const double dx = g->xs[a] - g->xs[b], dy = g->ys[a] - g->ys[b];
            if (b != a && dx * dx + dy * dy < c2) {
                if (nb) nb[k] = (int32_t)b;
                k++;
            }
        }
    return k;
}

/* The particles and the ghosts of a periodic box (box: see images), sorted into cells of side
   cut (grid_alloc's cells are 2h' wide: h' = cut / 2); then each particle's neighbours within
   cut at the sorted positions, a count sweep and a fill. */
static int rows_build(Rows *r, int64_t n, const double *x, const double *y, const double *m,
                      const double *box, double h, double skin) {
    Grid *g = &r->g;
    memset(r, 0, sizeof(*r));
    r->n = n; r->h = h; r->cut = 2.0 * h + skin;
    double ox[3], oy[3];
    int64_t ng = 0;
    for (int64_t i = 0; i < n; i++) ng += images(x[i], y[i], box, r->cut, ox, oy);
    double *ex = malloc((n + ng) * sizeof(double)), *ey = malloc((n + ng) * sizeof(double));
    double *em = malloc((n + ng) * sizeof(double));
    int64_t *src = malloc((n + ng) * sizeof(int64_t)), *slot = malloc((n + ng) * sizeof(int64_t));
    r->orig = malloc((n + ng) * sizeof(int64_t));
    r->gs = malloc((ng + 1) * sizeof(int64_t)); r->gsrc = malloc((ng + 1) * sizeof(int64_t));
    r->gdx = malloc((ng + 1) * sizeof(double)); r->gdy = malloc((ng + 1) * sizeof(double));
    int fail = !ex || !ey || !em || !src || !slot || !r->orig || !r->gs || !r->gsrc || !r->gdx
               || !r->gdy;
    if (!fail) {
        int64_t e = n;
        for (int64_t i = 0; i < n; i++) {
            ex[i] = x[i]; ey[i] = y[i]; em[i] = m[i]; src[i] = i;
            const int k = images(x[i], y[i], box, r->cut, ox, oy);
            for (int j = 0; j < k; j++, e++) {
                ex[e] = x[i] + ox[j]; ey[e] = y[i] + oy[j]; em[e] = m[i]; src[e] = i;
            }
        }
        fail = grid_alloc(g, n + ng, ex, ey, 0.5 * r->cut);
    }
    if (!fail) {
        grid_sort(g, ex, ey, em);
        for (int64_t s = 0; s < n + ng; s++) {
            r->orig[s] = src[g->perm[s]];
            if (g->perm[s] < n) slot[g->perm[s]] = s;
        }
        for (int64_t s = 0; s < n + ng; s++)
            if (g->perm[s] >= n) {
                const int64_t e = g->perm[s];
                r->gs[r->ng] = s; r->gsrc[r->ng] = slot[src[e]];
                r->gdx[r->ng] = ex[e] - x[src[e]]; r->gdy[r->ng++] = ey[e] - y[src[e]];
            }
        fail = !(r->off = malloc((n + ng + 1) * sizeof(int64_t)));
    }
    free(ex); free(ey); free(em); free(src); free(slot);
    if (fail) return -1;
    const double c2 = r->cut * r->cut;
    for (int fill = 0; fill < 2; fill++) {
        int64_t k = 0;
        for (int64_t cy = 0; cy < g->ncy; cy++)
            for (int64_t cx = 0; cx < g->ncx; cx++) {
                const int64_t c = cy * g->ncx + cx;
                for (int64_t a = g->start[c]; a < g->start[c + 1]; a++) {
                    r->off[a] = k;
                    if (g->perm[a] < n)  /* a ghost gathers nothing */
                        k += row(g, a, cx, cy, c2, fill ? r->nb + k : NULL);
                }
            }
        r->off[g->n] = k;
        if (!fill && !(r->nb = malloc((k > 0 ? k : 1) * sizeof(int32_t)))) return -1;
    }
    return 0;
}

/* A field's ghosts from their sources, after the sweep that changed it (off: add the offsets,
   for positions). */
static void refresh(const Rows *r, double *f, const double *off) {
    for (int64_t k = 0; k < r->ng; k++) f[r->gs[k]] = f[r->gsrc[k]] + (off ? off[k] : 0.0);
}

/* The caller's per-particle array into slot order, and back (ghosts left out). */
static void load(const Rows *r, const double *in, double *out) {
    for (int64_t s = 0; s < r->g.n; s++) out[s] = in[r->orig[s]];
}

static void store(const Rows *r, const double *in, double *out) {
    for (int64_t s = 0; s < r->g.n; s++)
        if (r->g.perm[s] < r->n) out[r->g.perm[s]] = in[s];
}

static inline double m4_w(double q) {
    double t2 = 2.0 - q, t1 = 1.0 - q;
    t2 = t2 > 0.0 ? t2 : 0.0;
    t1 = t1 > 0.0 ? t1 : 0.0;
    return 0.25 * t2 * t2 * t2 - t1 * t1 * t1;
}

/* w'(q) / q, 0 at q = 0 (coincident particles exert no force), as selects. */
static inline double m4_dw_q(double q) {
    const double qs = q > 0.0 ? q : 1.0;
    double t2 = 2.0 - qs, t1 = 1.0 - qs;
    t2 = t2 > 0.0 ? t2 : 0.0;
    t1 = t1 > 0.0 ? t1 : 0.0;
    const double d = (3.0 * t1 * t1 - 0.75 * t2 * t2) / qs;
    return q > 0.0 ? d : 0.0;
}

/* sum_b m_b w(q_ab) over a's row and the self term, at positions (x, y): rho_a h^2 / sigma. */
static inline double w_sum(const Rows *r, int64_t a, const double *x, const double *y,
                           const double *m) {
    const double inv_h = 1.0 / r->h, xa = x[a], ya = y[a];
    const int32_t *nb = r->nb;
    double s = m[a] * m4_w(0.0);
#pragma omp simd reduction(+ : s)
    for (int64_t k = r->off[a]; k < r->off[a + 1]; k++) {
        const int32_t b = nb[k];
        const double dx = xa - x[b], dy = ya - y[b];
        s += m[b] * m4_w(sqrt(dx * dx + dy * dy) * inv_h);
    }
    return s;
}

/* The largest distance of (x, y) from the list's positions. */
static double shift(const Rows *r, const double *x, const double *y) {
    double s2 = 0.0;
#pragma omp simd reduction(max : s2)
    for (int64_t a = 0; a < r->g.n; a++) {
        const double dx = x[a] - r->g.xs[a], dy = y[a] - r->g.ys[a], d2 = dx * dx + dy * dy;
        s2 = d2 > s2 ? d2 : s2;
    }
    return sqrt(s2);
}

/* ------------------------------------------------------------------------------------------
   Density homogenisation: one corrector iteration. */

typedef struct { double dt, c, rho0; double *xs, *ys, *rho, *pt; } Corrector;

static void corrector_iteration(const Rows *r, const Corrector *k, double *vx, double *vy) {
    const int64_t n = r->g.n;
    const double *x = r->g.xs, *y = r->g.ys, *m = r->g.ms, dt = k->dt;
    const double inv_h = 1.0 / r->h, norm = SIGMA_M4 * inv_h * inv_h;
    const double push = -k->c * norm * inv_h * inv_h, rho0 = k->rho0;  /* push: -C sigma / h^4 */
    double *restrict xs = k->xs, *restrict ys = k->ys, *restrict rho = k->rho, *restrict pt = k->pt;
#pragma omp simd
    for (int64_t a = 0; a < n; a++) {
        xs[a] = x[a] + dt * vx[a];
        ys[a] = y[a] + dt * vy[a];
    }
    refresh(r, xs, r->gdx);
    refresh(r, ys, r->gdy);
    for (int64_t a = 0; a < n; a++) {
        rho[a] = norm * w_sum(r, a, xs, ys, m);
        pt[a] = (rho[a] - rho0) / (rho[a] * rho[a]);
    }
    refresh(r, pt, NULL);
    const int32_t *nb = r->nb;
    for (int64_t a = 0; a < n; a++) {
        const double xa = xs[a], ya = ys[a], pa = pt[a];
        double sx = 0.0, sy = 0.0;
#pragma omp simd reduction(+ : sx, sy)
        for (int64_t j = r->off[a]; j < r->off[a + 1]; j++) {
            const int32_t b = nb[j];
            const double rx = xa - xs[b], ry = ya - ys[b];
            const double f = m[b] * (pa + pt[b]) * m4_dw_q(sqrt(rx * rx + ry * ry) * inv_h);
            sx += f * rx;
            sy += f * ry;
        }
        vx[a] += push * sx;
        vy[a] += push * sy;
    }
}

/* `reps` times: n_iter iterations from the velocities (vx0, vy0), each call timed. out[0] =
   median seconds of one iteration (a call over n_iter), out[1] = the list's entries, out[2] = the
   largest shift from the list's positions after the last call. vx, vy, rho (caller's order):
   after n_iter iterations. box = (x0, y0, Lx, Ly), L = 0 for an open axis; prm = (h, skin, dt,
   C, rho0). Returns 0, or -1 on no memory. */
int corrector_ref(int64_t n, const double *x, const double *y, const double *m,
                  const double *vx0, const double *vy0, const double *box, const double *prm,
                  int n_iter, int reps, double *vx, double *vy, double *rho, double *out) {
    Rows r;
    if (n <= 0 || reps <= 0 || n_iter <= 0) return -1;
    if (rows_build(&r, n, x, y, m, box, prm[0], prm[1])) { rows_free(&r); return -1; }
    const int64_t ns = r.g.n;
    Corrector k = {.dt = prm[2], .c = prm[3], .rho0 = prm[4]};
    double *buf = malloc(6 * ns * sizeof(double)), *t = malloc(reps * sizeof(double));
    int fail = !buf || !t;
    if (!fail) {
        memset(buf, 0, 6 * ns * sizeof(double));  /* the page faults of fresh buffers, untimed */
        double *svx = buf + 4 * ns, *svy = buf + 5 * ns;
        k.xs = buf; k.ys = buf + ns; k.rho = buf + 2 * ns; k.pt = buf + 3 * ns;
        for (int rep = 0; rep < reps; rep++) {
            load(&r, vx0, svx);
            load(&r, vy0, svy);
            const double t0 = now();
            for (int it = 0; it < n_iter; it++) corrector_iteration(&r, &k, svx, svy);
            t[rep] = (now() - t0) / n_iter;
        }
        store(&r, svx, vx); store(&r, svy, vy); store(&r, k.rho, rho);
        out[0] = median(t, reps);
        out[1] = (double)r.off[ns];
        out[2] = shift(&r, k.xs, k.ys);
    }
    free(buf); free(t); rows_free(&r);
    return fail ? -1 : 0;
}

/* ------------------------------------------------------------------------------------------
   WCSPH: one kick-drift-kick step. */

typedef struct {
    double dt, rho0, c2, gamma, p_bg, nu, eta2, dhc, eta2d;
    double *x, *y, *vx, *vy, *ax, *ay, *rho, *rho_new, *pt, *xm, *ym;
} Wcsph;

/* pt = p / rho^2 from the Tait equation of state. */
static void tait(int64_t n, const Wcsph *w) {
    const double rho0 = w->rho0, gamma = w->gamma, b = w->c2 * rho0 / gamma, p_bg = w->p_bg;
    const double *restrict rho = w->rho;
    double *restrict pt = w->pt;
    for (int64_t a = 0; a < n; a++)
        pt[a] = (b * (pow(rho[a] / rho0, gamma) - 1.0) + p_bg) / (rho[a] * rho[a]);
}

/* rho_new = rho + dt R at the midpoint positions (xm, ym) with the half-kicked velocities. */
static void continuity(const Rows *r, const Wcsph *w) {
    const double inv_h = 1.0 / r->h, gn = SIGMA_M4 * inv_h * inv_h * inv_h * inv_h;
    const double *restrict xm = w->xm, *restrict ym = w->ym, *restrict vx = w->vx,
                 *restrict vy = w->vy, *restrict rho = w->rho, *m = r->g.ms;
    const double dt = w->dt, dhc = w->dhc, eta2d = w->eta2d;
    double *restrict rho_new = w->rho_new;
    const int32_t *nb = r->nb;
    for (int64_t a = 0; a < r->g.n; a++) {
        const double xa = xm[a], ya = ym[a], ua = vx[a], va = vy[a], ra = rho[a];
        double s = 0.0, d = 0.0;
#pragma omp simd reduction(+ : s, d)
        for (int64_t j = r->off[a]; j < r->off[a + 1]; j++) {
            const int32_t b = nb[j];
            const double rx = xa - xm[b], ry = ya - ym[b], r2 = rx * rx + ry * ry;
            const double g = gn * m4_dw_q(sqrt(r2) * inv_h), gx = g * rx, gy = g * ry;
            s += m[b] * ((ua - vx[b]) * gx + (va - vy[b]) * gy);
            d += m[b] / rho[b] * 2.0 * (ra - rho[b]) * (rx * gx + ry * gy) / (r2 + eta2d);
        }
        rho_new[a] = ra + dt * (s + dhc * d);
    }
}

/* a = the pressure force + Morris viscosity at (x, y) with rho, v, pt: one pair loop. */
static void forces(const Rows *r, const Wcsph *w) {
    const double inv_h = 1.0 / r->h, gn = SIGMA_M4 * inv_h * inv_h * inv_h * inv_h;
    const double *restrict x = w->x, *restrict y = w->y, *restrict vx = w->vx,
                 *restrict vy = w->vy, *restrict rho = w->rho, *restrict pt = w->pt,
                 *m = r->g.ms, nu = w->nu, eta2 = w->eta2;
    double *restrict ax = w->ax, *restrict ay = w->ay;
    const int32_t *nb = r->nb;
    for (int64_t a = 0; a < r->g.n; a++) {
        const double xa = x[a], ya = y[a], ua = vx[a], va = vy[a], ra = rho[a], pa = pt[a];
        double px = 0.0, py = 0.0, qx = 0.0, qy = 0.0;
#pragma omp simd reduction(+ : px, py, qx, qy)
        for (int64_t j = r->off[a]; j < r->off[a + 1]; j++) {
            const int32_t b = nb[j];
            const double rx = xa - x[b], ry = ya - y[b], r2 = rx * rx + ry * ry;
            const double g = gn * m4_dw_q(sqrt(r2) * inv_h), gx = g * rx, gy = g * ry;
            const double f = m[b] * (pa + pt[b]);
            px += f * gx;
            py += f * gy;
            const double k = m[b] * nu * (ra + rho[b]) / (ra * rho[b]) * (rx * gx + ry * gy)
                             / (r2 + eta2);
            qx += k * (ua - vx[b]);
            qy += k * (va - vy[b]);
        }
        ax[a] = qx - px;
        ay[a] = qy - py;
    }
}

/* The second kick, or the first with the midpoint positions: ghosts' accelerations are 0, so
   their velocities (and midpoints) come from their sources after each. */
static void kick(const Rows *r, Wcsph *w, int midpoint) {
    const double half = 0.5 * w->dt;
    double *restrict x = w->x, *restrict y = w->y, *restrict vx = w->vx, *restrict vy = w->vy;
    double *restrict xm = w->xm, *restrict ym = w->ym;
    const double *restrict ax = w->ax, *restrict ay = w->ay;
#pragma omp simd
    for (int64_t a = 0; a < r->g.n; a++) {
        vx[a] += half * ax[a];
        vy[a] += half * ay[a];
        xm[a] = x[a] + half * vx[a];  /* after the second kick: unused, cheaper than a branch */
        ym[a] = y[a] + half * vy[a];
    }
    refresh(r, vx, NULL);
    refresh(r, vy, NULL);
    if (midpoint) { refresh(r, xm, r->gdx); refresh(r, ym, r->gdy); }
}

static void wcsph_step(const Rows *r, Wcsph *w) {
    const double dt = w->dt;
    kick(r, w, 1);
    continuity(r, w);
    double *swap = w->rho; w->rho = w->rho_new; w->rho_new = swap;
    refresh(r, w->rho, NULL);
    double *restrict x = w->x, *restrict y = w->y;
    const double *restrict vx = w->vx, *restrict vy = w->vy;
#pragma omp simd
    for (int64_t a = 0; a < r->g.n; a++) {
        x[a] += dt * vx[a];
        y[a] += dt * vy[a];
    }
    refresh(r, x, r->gdx);
    refresh(r, y, r->gdy);
    tait(r->g.n, w);  /* a ghost's rho is its source's: so is its pt */
    forces(r, w);
    kick(r, w, 0);
}

/* From the state (x0, y0, vx0, vy0) and rho = its summation density (sphlab's prepare), the
   acceleration there (untimed), then `steps` steps, each timed. out[0] = median seconds of a
   step, out[1] = the list's entries, out[2] = the largest shift from the list's positions.
   x, y, vx, vy, rho (caller's order): the state after the steps (positions not wrapped into
   the box). box as corrector_ref's; prm = (h, skin, dt, rho0, c, gamma, p_bg, nu, eta^2,
   dhc = delta h c, eta_d^2). Returns 0, or -1 on no memory. */
int wcsph_ref(int64_t n, const double *x0, const double *y0, const double *m,
              const double *vx0, const double *vy0, const double *box, const double *prm,
              int steps, double *x, double *y, double *vx, double *vy, double *rho, double *out) {
    Rows r;
    if (n <= 0 || steps <= 0) return -1;
    if (rows_build(&r, n, x0, y0, m, box, prm[0], prm[1])) { rows_free(&r); return -1; }
    const int64_t ns = r.g.n;
    Wcsph w = {.dt = prm[2], .rho0 = prm[3], .c2 = prm[4] * prm[4], .gamma = prm[5],
               .p_bg = prm[6], .nu = prm[7], .eta2 = prm[8], .dhc = prm[9], .eta2d = prm[10]};
    double *buf = malloc(11 * ns * sizeof(double)), *t = malloc(steps * sizeof(double));
    int fail = !buf || !t;
    if (!fail) {
        memset(buf, 0, 11 * ns * sizeof(double));  /* the page faults of fresh buffers, untimed */
        double **arr[] = {&w.x, &w.y, &w.vx, &w.vy, &w.ax, &w.ay, &w.rho, &w.rho_new, &w.pt,
                          &w.xm, &w.ym};
        for (int i = 0; i < 11; i++) *arr[i] = buf + i * ns;
        memcpy(w.x, r.g.xs, ns * sizeof(double));
        memcpy(w.y, r.g.ys, ns * sizeof(double));
        load(&r, vx0, w.vx);
        load(&r, vy0, w.vy);
        const double norm = SIGMA_M4 / (r.h * r.h);
        for (int64_t a = 0; a < ns; a++) w.rho[a] = norm * w_sum(&r, a, w.x, w.y, r.g.ms);
        refresh(&r, w.rho, NULL);
        tait(ns, &w);
        forces(&r, &w);
        for (int st = 0; st < steps; st++) {
            const double t0 = now();
            wcsph_step(&r, &w);
            t[st] = now() - t0;
        }
        store(&r, w.x, x); store(&r, w.y, y); store(&r, w.vx, vx); store(&r, w.vy, vy);
        store(&r, w.rho, rho);
        out[0] = median(t, steps);
        out[1] = (double)r.off[ns];
        out[2] = shift(&r, w.x, w.y);
    }
    free(buf); free(t); rows_free(&r);
    return fail ? -1 : 0;
}
