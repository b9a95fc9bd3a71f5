/* Compiled loops of the control period (docs/concepts/reactive-control.md#compiled-loops).
 *
 * Each function is the plain-float loop of a numpy (or plain Python) computation in rip_opt.reactive
 * (range_sensor, distance, local_freespace, controller, switches) with the same IEEE operations in the
 * same order: elementwise products, sums, quotients, square roots and libm's pow round the same in C as
 * there, so the results are the same floats (the module is built with -ffp-contract=off: no fused
 * multiply-adds).  Matrix products stay in numpy, whose BLAS kernels round differently from plain floats;
 * the callers pass their results in.
 *
 * Arrays come through the buffer protocol (C-contiguous float64 or int64) and results are written into
 * arrays the caller allocated, so the module needs neither numpy's headers nor its C API.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#define MAX_BUFFERS 24

typedef struct {
    Py_buffer views[MAX_BUFFERS];
    int count;
} Buffers;

static void release_all(Buffers *held) {
    for (int k = 0; k < held->count; k++) {
        PyBuffer_Release(&held->views[k]);
    }
    held->count = 0;
}

/* A C-contiguous buffer of `length` items of `kind` ('d' float64 or 'q' int64); length < 0: any. */
static void *take(Buffers *held, PyObject *obj, char kind, Py_ssize_t length, int writable, const char *name,
                  Py_ssize_t *out_length) {
    if (held->count >= MAX_BUFFERS) {
        PyErr_SetString(PyExc_RuntimeError, "too many buffers");
        return NULL;
    }
    Py_buffer *view = &held->views[held->count];
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) != 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected a C-contiguous%s array", name, writable ? " writable" : "");
        return NULL;
    }
    held->count++;
    const char *format = view->format ? view->format : "B";
    if (format[0] == '<' || format[0] == '=' || format[0] == '@') {
        format++;
    }
    int ok = view->itemsize == 8 && format[1] == '\0'
             && (kind == 'd' ? format[0] == 'd' : (format[0] == 'q' || format[0] == 'l'));
    if (!ok) {
        PyErr_Format(PyExc_TypeError, "%s: expected %s items, got format %s", name,
                     kind == 'd' ? "float64" : "int64", view->format ? view->format : "?");
        return NULL;
    }
    Py_ssize_t n = view->len / 8;
    if (length >= 0 && n != length) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items, got %zd", name, length, n);
        return NULL;
    }
    if (out_length) {
        *out_length = n;
    }
    return view->buf;
}

/* ray_hits(u, a_x, a_y, minus_ex, minus_ey, owner, uw, c, max_range, n_polygons, origin_x, origin_y,
 *          out_ranges, out_hit_index, out_points)
 *
 * Per ray i (direction u (n, 2)) the least hit distance over the candidate edges j (range_sensor._edge_hits):
 * with w = a − origin, den = u_x (−e_y) − u_y (−e_x), t = (w_x (−e_y) − w_y (−e_x)) / den,
 * s = (u_x w_y − u_y w_x) / den, a hit when |den| > 1e-15, t ≥ 0, 0 ≤ s ≤ 1 and t ≤ max_range; the first
 * least t wins (numpy's argmin).  Over the disks q (range_sensor._disk_hits; uw (n, k) = u·w the caller's
 * matrix product, c = |w|² − r²): Δ = uw² − c, t = −uw − √max(Δ, 0) (−uw + √… when c < 0), a hit when
 * Δ ≥ 0 and 0 ≤ t ≤ max_range.  A disk wins only when strictly nearer (RangeSensor.scan); a ray with no
 * hit reads max_range and index −1; its end point is origin + range · u.  Returns the indices hit, increasing.
 */
static PyObject *ray_hits(PyObject *self, PyObject *args) {
    PyObject *o_u, *o_ax, *o_ay, *o_mex, *o_mey, *o_owner, *o_uw, *o_c, *o_ranges, *o_index, *o_points;
    double max_range, ox, oy;
    Py_ssize_t n_polygons;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOOOOdnddOOO", &o_u, &o_ax, &o_ay, &o_mex, &o_mey, &o_owner, &o_uw, &o_c,
                          &max_range, &n_polygons, &ox, &oy, &o_ranges, &o_index, &o_points)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t n2 = 0, m = 0, k = 0;
    const double *u = take(&held, o_u, 'd', -1, 0, "u", &n2);
    const double *ax = u ? take(&held, o_ax, 'd', -1, 0, "a_x", &m) : NULL;
    const double *ay = ax ? take(&held, o_ay, 'd', m, 0, "a_y", NULL) : NULL;
    const double *mex = ay ? take(&held, o_mex, 'd', m, 0, "minus_ex", NULL) : NULL;
    const double *mey = mex ? take(&held, o_mey, 'd', m, 0, "minus_ey", NULL) : NULL;
    const int64_t *owner = mey ? take(&held, o_owner, 'q', m, 0, "owner", NULL) : NULL;
    const double *c = owner ? take(&held, o_c, 'd', -1, 0, "c", &k) : NULL;
    const Py_ssize_t n = n2 / 2;
    const double *uw = c ? take(&held, o_uw, 'd', n * k, 0, "uw", NULL) : NULL;
    double *ranges = uw ? take(&held, o_ranges, 'd', n, 1, "out_ranges", NULL) : NULL;
    int64_t *hit_index = ranges ? take(&held, o_index, 'q', n, 1, "out_hit_index", NULL) : NULL;
    double *points = hit_index ? take(&held, o_points, 'd', 2 * n, 1, "out_points", NULL) : NULL;
    if (!points || n2 % 2) {
        if (points) {
            PyErr_SetString(PyExc_ValueError, "u: expected (n, 2) directions");
        }
        release_all(&held);
        return NULL;
    }
    /* per edge, once: w = a − origin and t's numerator (the same floats as in every ray's pair) */
    double *edge_terms = PyMem_Malloc((size_t)(3 * (m > 0 ? m : 1)) * sizeof(double));
    if (!edge_terms) {
        release_all(&held);
        return PyErr_NoMemory();
    }
    double *wxs = edge_terms, *wys = edge_terms + m, *num_t = edge_terms + 2 * m;
    for (Py_ssize_t j = 0; j < m; j++) {
        wxs[j] = ax[j] - ox;
        wys[j] = ay[j] - oy;
        num_t[j] = wxs[j] * mey[j] - wys[j] * mex[j];
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        const double rx = u[2 * i], ry = u[2 * i + 1];
        double t_best = INFINITY;
        Py_ssize_t best = 0;
        for (Py_ssize_t j = 0; j < m; j++) {
            /* the conditions of a hit in turn, each quotient only when the earlier ones hold */
            const double den = rx * mey[j] - ry * mex[j];
            if (!(fabs(den) > 1e-15)) {
                continue;
            }
            const double t = num_t[j] / den;
            if (!(t >= 0 && t <= max_range && t < t_best)) {
                continue;
            }
            const double s = (rx * wys[j] - ry * wxs[j]) / den;
            if (s >= 0 && s <= 1) {
                t_best = t;
                best = j;
            }
        }
        int64_t index = m ? owner[best] : -1;
        if (k) {
            double t_disk = INFINITY;
            Py_ssize_t disk = 0;
            const double *row = uw + i * k;
            for (Py_ssize_t q = 0; q < k; q++) {
                const double b = row[q];
                const double disc = b * b - c[q];
                const double root = sqrt(disc > 0.0 ? disc : 0.0);
                const double t = c[q] < 0.0 ? -b + root : -b - root;
                if (disc >= 0.0 && t >= 0.0 && t <= max_range && t < t_disk) {
                    t_disk = t;
                    disk = q;
                }
            }
            if (t_disk < t_best) {
                t_best = t_disk;
                index = (int64_t)(n_polygons + disk);
            }
        }
        const int got = isfinite(t_best);
        const double range = got ? t_best : max_range;
        ranges[i] = range;
        hit_index[i] = got ? index : -1;
        points[2 * i] = ox + range * rx;
        points[2 * i + 1] = oy + range * ry;
    }
    /* the indices some ray hit, increasing (RangeScan.hit_geometries) */
    const Py_ssize_t n_ids = n_polygons + k;
    unsigned char *seen = PyMem_Calloc((size_t)(n_ids > 0 ? n_ids : 1), 1);
    if (!seen) {
        PyMem_Free(edge_terms);
        release_all(&held);
        return PyErr_NoMemory();
    }
    Py_ssize_t n_seen = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        const int64_t index = hit_index[i];
        if (index >= 0 && index < n_ids && !seen[index]) {
            seen[index] = 1;
            n_seen++;
        }
    }
    PyObject *hits = PyTuple_New(n_seen);
    for (Py_ssize_t q = 0, slot = 0; hits && q < n_ids; q++) {
        if (seen[q]) {
            PyObject *value = PyLong_FromSsize_t(q);
            if (!value) {
                Py_CLEAR(hits);
                break;
            }
            PyTuple_SET_ITEM(hits, slot++, value);
        }
    }
    PyMem_Free(seen);
    PyMem_Free(edge_terms);
    release_all(&held);
    return hits;
}

/* polygon_distances(points, a_x, a_y, ab_x, ab_y, b_y, denom, dy, starts, out_sd, out_grad, out_near)
 *
 * For each point p and polygon (edges starts[k] … starts[k+1] − 1; distance.EdgeSet._query_xy):
 *   t = clip(((p_x − a_x)(b − a)_x + (p_y − a_y)(b − a)_y) / ‖b − a‖², 0, 1), nearest a + t (b − a),
 *   the first edge of least d² = (p_x − n_x)² + (p_y − n_y)², inside (sign −1) when the ray p + (s, 0)
 *   crosses an odd number of edges ((a_y > p_y) ≠ (b_y > p_y) and p_x < (p_y − a_y)(b − a)_x / dy + a_x),
 *   sd = sign √d², gradient sign (p − nearest) / √d² (zero on the boundary).
 * out_sd (P, k), out_grad (P, k, 2), out_near (P, k, 2) or None.
 */
static PyObject *polygon_distances(PyObject *self, PyObject *args) {
    PyObject *o_p, *o_ax, *o_ay, *o_abx, *o_aby, *o_by, *o_den, *o_dy, *o_starts, *o_sd, *o_grad, *o_near;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOOO", &o_p, &o_ax, &o_ay, &o_abx, &o_aby, &o_by, &o_den, &o_dy,
                          &o_starts, &o_sd, &o_grad, &o_near)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t n2 = 0, m = 0, k = 0;
    const double *p = take(&held, o_p, 'd', -1, 0, "points", &n2);
    const double *ax = p ? take(&held, o_ax, 'd', -1, 0, "a_x", &m) : NULL;
    const double *ay = ax ? take(&held, o_ay, 'd', m, 0, "a_y", NULL) : NULL;
    const double *abx = ay ? take(&held, o_abx, 'd', m, 0, "ab_x", NULL) : NULL;
    const double *aby = abx ? take(&held, o_aby, 'd', m, 0, "ab_y", NULL) : NULL;
    const double *by = aby ? take(&held, o_by, 'd', m, 0, "b_y", NULL) : NULL;
    const double *den = by ? take(&held, o_den, 'd', m, 0, "denom", NULL) : NULL;
    const double *dyv = den ? take(&held, o_dy, 'd', m, 0, "dy", NULL) : NULL;
    const int64_t *starts = dyv ? take(&held, o_starts, 'q', -1, 0, "starts", &k) : NULL;
    const Py_ssize_t n_points = n2 / 2;
    double *sd = starts ? take(&held, o_sd, 'd', n_points * k, 1, "out_sd", NULL) : NULL;
    double *grad = sd ? take(&held, o_grad, 'd', 2 * n_points * k, 1, "out_grad", NULL) : NULL;
    double *near = NULL;
    if (grad && o_near != Py_None) {
        near = take(&held, o_near, 'd', 2 * n_points * k, 1, "out_near", NULL);
        if (!near) {
            grad = NULL;
        }
    }
    if (!grad || n2 % 2) {
        if (grad) {
            PyErr_SetString(PyExc_ValueError, "points: expected (P, 2) coordinates");
        }
        release_all(&held);
        return NULL;
    }
    for (Py_ssize_t k0 = 0; k0 < k; k0++) {
        if (starts[k0] < 0 || starts[k0] >= m || (k0 && starts[k0] <= starts[k0 - 1])) {
            PyErr_SetString(PyExc_ValueError, "starts: expected increasing edge indices");
            release_all(&held);
            return NULL;
        }
    }
    for (Py_ssize_t i = 0; i < n_points; i++) {
        const double px = p[2 * i], py = p[2 * i + 1];
        for (Py_ssize_t q = 0; q < k; q++) {
            const Py_ssize_t lo = (Py_ssize_t)starts[q], hi = q + 1 < k ? (Py_ssize_t)starts[q + 1] : m;
            double best = INFINITY, best_x = 0.0, best_y = 0.0;
            int crossings = 0;
            for (Py_ssize_t j = lo; j < hi; j++) {
                double t = (px - ax[j]) * abx[j];
                t += (py - ay[j]) * aby[j];
                t /= den[j];
                t = t > 0.0 ? t : 0.0;
                t = t < 1.0 ? t : 1.0;
                const double nx = t * abx[j] + ax[j];
                const double ny = t * aby[j] + ay[j];
                const double dx = px - nx, dy = py - ny;
                double d2 = dx * dx;
                d2 += dy * dy;
                if (d2 < best || j == lo) {
                    best = d2;
                    best_x = nx;
                    best_y = ny;
                }
                if ((ay[j] > py) != (by[j] > py) && px < (py - ay[j]) * abx[j] / dyv[j] + ax[j]) {
                    crossings++;
                }
            }
            const double sign = crossings % 2 == 1 ? -1.0 : 1.0;
            const double dist = sqrt(best);
            const double safe = dist > 0 ? dist : 1.0;
            double gx = (px - best_x) / safe, gy = (py - best_y) / safe;
            if (dist == 0) {
                gx = 0.0;
                gy = 0.0;
            }
            const Py_ssize_t cell = i * k + q;
            sd[cell] = dist * sign;
            grad[2 * cell] = gx * sign;
            grad[2 * cell + 1] = gy * sign;
            if (near) {
                near[2 * cell] = best_x;
                near[2 * cell + 1] = best_y;
            }
        }
    }
    release_all(&held);
    Py_RETURN_NONE;
}

/* clip_convex(vertices, s, out) -> count
 *
 * Sutherland–Hodgman clip of the convex polygon `vertices` (m, 2) by s ≥ 0 given its side values s (m,)
 * (local_freespace._clip): edge k → k+1 emits v_k when s_k ≥ 0 and then v_k + t (v_{k+1} − v_k),
 * t = s_k / (s_k − s_{k+1}), when the signs differ.  out holds at least 2m rows.  The count is m (the
 * vertices themselves) when no s_k is negative, else 0 when none is positive or fewer than three remain.
 */
static PyObject *clip_convex(PyObject *self, PyObject *args) {
    PyObject *o_v, *o_s, *o_out;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOO", &o_v, &o_s, &o_out)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t m = 0, room = 0;
    const double *s = take(&held, o_s, 'd', -1, 0, "s", &m);
    const double *v = s ? take(&held, o_v, 'd', 2 * m, 0, "vertices", NULL) : NULL;
    double *out = v ? take(&held, o_out, 'd', -1, 1, "out", &room) : NULL;
    if (!out) {
        release_all(&held);
        return NULL;
    }
    if (room < 4 * m) {
        PyErr_Format(PyExc_ValueError, "out: expected room for %zd rows", 2 * m);
        release_all(&held);
        return NULL;
    }
    double lowest = INFINITY, highest = -INFINITY;
    for (Py_ssize_t k = 0; k < m; k++) {
        lowest = s[k] < lowest ? s[k] : lowest;
        highest = s[k] > highest ? s[k] : highest;
    }
    if (lowest >= 0) {  /* nothing outside: the polygon itself, as local_freespace._clip */
        memcpy(out, v, (size_t)(2 * m) * sizeof(double));
        release_all(&held);
        return PyLong_FromSsize_t(m);
    }
    if (highest <= 0) {  /* nothing strictly inside: empty */
        release_all(&held);
        return PyLong_FromSsize_t(0);
    }
    Py_ssize_t count = 0;
    for (Py_ssize_t k = 0; k < m; k++) {
        const Py_ssize_t j = k + 1 < m ? k + 1 : 0;
        const double sk = s[k], sj = s[j];
        const int keep = sk >= 0;
        if (keep) {
            out[2 * count] = v[2 * k];
            out[2 * count + 1] = v[2 * k + 1];
            count++;
        }
        if (keep != (sj >= 0)) {
            const double t = sk / (sk - sj);
            const double xk = v[2 * k], yk = v[2 * k + 1], xj = v[2 * j], yj = v[2 * j + 1];
            out[2 * count] = xk + t * (xj - xk);
            out[2 * count + 1] = yk + t * (yj - yk);
            count++;
        }
    }
    release_all(&held);
    return PyLong_FromSsize_t(count < 3 ? 0 : count);
}

/* model_obstacle_points(y_x, y_y, centers, radii, vertices, normals, sd, grad, body, movable_centers,
 *                       movable_radii, out)
 *
 * The nearest point of every free-space obstacle to the model position y (controller
 * ReactiveController._model_obstacle_points), in this order:
 *   model disks      c + (r (y − c)) / ‖y − c‖            (‖·‖ 1 when 0);
 *   workspace edges  y − ((y − v)·n) n                    (vertex v, inward unit normal n);
 *   convex obstacles (y − sd ∇) + body ∇                  (signed distance sd, gradient ∇ at y);
 *   movable disks    c + (r + body) ((y − c) / ‖y − c‖).
 * out holds one row per centre, vertex, distance and movable centre.
 */
static PyObject *model_obstacle_points(PyObject *self, PyObject *args) {
    PyObject *o_c, *o_r, *o_v, *o_n, *o_sd, *o_g, *o_mc, *o_mr, *o_out;
    double yx, yy, body;
    (void)self;
    if (!PyArg_ParseTuple(args, "ddOOOOOOdOOO", &yx, &yy, &o_c, &o_r, &o_v, &o_n, &o_sd, &o_g, &body, &o_mc,
                          &o_mr, &o_out)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t n_disks = 0, n_edges = 0, n_convex = 0, n_movable = 0;
    const double *r = take(&held, o_r, 'd', -1, 0, "radii", &n_disks);
    const double *c = r ? take(&held, o_c, 'd', 2 * n_disks, 0, "centers", NULL) : NULL;
    const double *v = c ? take(&held, o_v, 'd', -1, 0, "vertices", &n_edges) : NULL;
    n_edges /= 2;
    const double *nrm = v ? take(&held, o_n, 'd', 2 * n_edges, 0, "normals", NULL) : NULL;
    const double *sd = nrm ? take(&held, o_sd, 'd', -1, 0, "sd", &n_convex) : NULL;
    const double *g = sd ? take(&held, o_g, 'd', 2 * n_convex, 0, "grad", NULL) : NULL;
    const double *mr = g ? take(&held, o_mr, 'd', -1, 0, "movable_radii", &n_movable) : NULL;
    const double *mc = mr ? take(&held, o_mc, 'd', 2 * n_movable, 0, "movable_centers", NULL) : NULL;
    double *out = mc ? take(&held, o_out, 'd', 2 * (n_disks + n_edges + n_convex + n_movable), 1, "out", NULL)
                     : NULL;
    if (!out) {
        release_all(&held);
        return NULL;
    }
    double *row = out;
    for (Py_ssize_t i = 0; i < n_disks; i++, row += 2) {
        const double gx = yx - c[2 * i], gy = yy - c[2 * i + 1];
        const double dist = sqrt(gx * gx + gy * gy);
        const double d = dist > 0 ? dist : 1.0;
        row[0] = c[2 * i] + r[i] * gx / d;
        row[1] = c[2 * i + 1] + r[i] * gy / d;
    }
    for (Py_ssize_t i = 0; i < n_edges; i++, row += 2) {
        const double nx = nrm[2 * i], ny = nrm[2 * i + 1];
        const double s = (yx - v[2 * i]) * nx + (yy - v[2 * i + 1]) * ny;
        row[0] = yx - s * nx;
        row[1] = yy - s * ny;
    }
    for (Py_ssize_t i = 0; i < n_convex; i++, row += 2) {
        const double gx = g[2 * i], gy = g[2 * i + 1];
        row[0] = (yx - sd[i] * gx) + body * gx;
        row[1] = (yy - sd[i] * gy) + body * gy;
    }
    for (Py_ssize_t i = 0; i < n_movable; i++, row += 2) {
        const double gx = yx - mc[2 * i], gy = yy - mc[2 * i + 1];
        const double dist = sqrt(gx * gx + gy * gy);
        const double d = dist > 0 ? dist : 1.0;
        const double reach = mr[i] + body;
        row[0] = mc[2 * i] + reach * (gx / d);
        row[1] = mc[2 * i + 1] + reach * (gy / d);
    }
    release_all(&held);
    Py_RETURN_NONE;
}

/* disk_terms(origin_x, origin_y, centers, radii, max_range, out_w, out_c) -> bool
 *
 * range_sensor._disk_terms' elementwise part: w = origin − c (k, 2), c = |w|² − r², and whether some disk
 * is within reach, |w|² ≤ (max_range + r)² (1 + 1e-9).  The products u·w stay with the caller (numpy).
 */
static PyObject *disk_terms(PyObject *self, PyObject *args) {
    PyObject *o_c, *o_r, *o_w, *o_cc;
    double ox, oy, max_range;
    (void)self;
    if (!PyArg_ParseTuple(args, "ddOOdOO", &ox, &oy, &o_c, &o_r, &max_range, &o_w, &o_cc)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t k = 0;
    const double *r = take(&held, o_r, 'd', -1, 0, "radii", &k);
    const double *c = r ? take(&held, o_c, 'd', 2 * k, 0, "centers", NULL) : NULL;
    double *w = c ? take(&held, o_w, 'd', 2 * k, 1, "out_w", NULL) : NULL;
    double *cc = w ? take(&held, o_cc, 'd', k, 1, "out_c", NULL) : NULL;
    if (!cc) {
        release_all(&held);
        return NULL;
    }
    int within = 0;
    for (Py_ssize_t q = 0; q < k; q++) {
        const double wx = ox - c[2 * q], wy = oy - c[2 * q + 1];
        const double w2 = wx * wx + wy * wy;
        const double reach = max_range + r[q];
        within |= w2 <= reach * reach * (1.0 + 1e-9);
        w[2 * q] = wx;
        w[2 * q + 1] = wy;
        cc[q] = w2 - r[q] * r[q];
    }
    release_all(&held);
    return PyBool_FromLong(within);
}

/* barrier_rows(sd, grad, radius, point_x, point_y, movable_centers, movable_radii, share, out_h, out_grad)
 *
 * controller.ReactiveController.barriers: h_j = sd_j − radius and ∇h_j = ∇sd_j for every polygon (the
 * workspace boundary, row 0, with both negated: its inside is the free side), then per movable disk
 * h = (‖p − c‖ − r − radius) · share (share None: 1) and ∇h = (p − c)/‖p − c‖ (‖·‖ 1 when 0).
 */
static PyObject *barrier_rows(PyObject *self, PyObject *args) {
    PyObject *o_sd, *o_g, *o_mc, *o_mr, *o_share, *o_h, *o_out;
    double radius, px, py;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdddOOOOO", &o_sd, &o_g, &radius, &px, &py, &o_mc, &o_mr, &o_share, &o_h,
                          &o_out)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t k = 0, n_movable = 0;
    const double *sd = take(&held, o_sd, 'd', -1, 0, "sd", &k);
    const double *g = sd ? take(&held, o_g, 'd', 2 * k, 0, "grad", NULL) : NULL;
    const double *mr = g ? take(&held, o_mr, 'd', -1, 0, "movable_radii", &n_movable) : NULL;
    const double *mc = mr ? take(&held, o_mc, 'd', 2 * n_movable, 0, "movable_centers", NULL) : NULL;
    const double *share = NULL;
    int ok = mc != NULL;
    if (ok && o_share != Py_None) {
        share = take(&held, o_share, 'd', n_movable, 0, "share", NULL);
        ok = share != NULL;
    }
    double *h = ok ? take(&held, o_h, 'd', k + n_movable, 1, "out_h", NULL) : NULL;
    double *out = h ? take(&held, o_out, 'd', 2 * (k + n_movable), 1, "out_grad", NULL) : NULL;
    if (!out) {
        release_all(&held);
        return NULL;
    }
    for (Py_ssize_t j = 0; j < k; j++) {
        h[j] = (j == 0 ? -sd[j] : sd[j]) - radius;
        out[2 * j] = j == 0 ? -g[0] : g[2 * j];
        out[2 * j + 1] = j == 0 ? -g[1] : g[2 * j + 1];
    }
    for (Py_ssize_t q = 0; q < n_movable; q++) {
        const double gx = px - mc[2 * q], gy = py - mc[2 * q + 1];
        const double dist = sqrt(gx * gx + gy * gy);
        const double d = dist > 0 ? dist : 1.0;
        double value = dist - mr[q] - radius;
        if (share) {
            value = value * share[q];
        }
        h[k + q] = value;
        out[2 * (k + q)] = gx / d;
        out[2 * (k + q) + 1] = gy / d;
    }
    release_all(&held);
    Py_RETURN_NONE;
}

/* cell_and_cuts(y_x, y_y, half_range, unit, nearest, out_cell, out_dist, out_mids, out_units)
 *
 * local_freespace.local_free_space's set-up: the disk polygon y + (R/2) u_k, and per obstacle point q the
 * distance ‖y − q‖, the cut's midpoint (y + q)/2 and its unit normal (y − q)/‖y − q‖.
 */
static PyObject *cell_and_cuts(PyObject *self, PyObject *args) {
    PyObject *o_unit, *o_q, *o_cell, *o_dist, *o_mids, *o_units;
    double yx, yy, half;
    (void)self;
    if (!PyArg_ParseTuple(args, "dddOOOOOO", &yx, &yy, &half, &o_unit, &o_q, &o_cell, &o_dist, &o_mids, &o_units)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t n_sides = 0, n = 0;
    const double *unit = take(&held, o_unit, 'd', -1, 0, "unit", &n_sides);
    const double *q = unit ? take(&held, o_q, 'd', -1, 0, "nearest", &n) : NULL;
    n_sides /= 2;
    n /= 2;
    double *cell = q ? take(&held, o_cell, 'd', 2 * n_sides, 1, "out_cell", NULL) : NULL;
    double *dist = cell ? take(&held, o_dist, 'd', n, 1, "out_dist", NULL) : NULL;
    double *mids = dist ? take(&held, o_mids, 'd', 2 * n, 1, "out_mids", NULL) : NULL;
    double *units = mids ? take(&held, o_units, 'd', 2 * n, 1, "out_units", NULL) : NULL;
    if (!units) {
        release_all(&held);
        return NULL;
    }
    for (Py_ssize_t k = 0; k < n_sides; k++) {
        cell[2 * k] = yx + half * unit[2 * k];
        cell[2 * k + 1] = yy + half * unit[2 * k + 1];
    }
    for (Py_ssize_t k = 0; k < n; k++) {
        const double gx = yx - q[2 * k], gy = yy - q[2 * k + 1];
        const double d = sqrt(gx * gx + gy * gy);
        dist[k] = d;
        mids[2 * k] = 0.5 * (yx + q[2 * k]);
        mids[2 * k + 1] = 0.5 * (yy + q[2 * k + 1]);
        units[2 * k] = gx / d;
        units[2 * k + 1] = gy / d;
    }
    release_all(&held);
    Py_RETURN_NONE;
}

/* cell_normals(vertices, out_normals)
 *
 * local_freespace.ConvexCell's inward unit normals of a CCW polygon's edges k → k+1: with t = v_{k+1} − v_k,
 * n = (−t_y, t_x) / √(t_y² + t_x²) (the length 1 when 0).
 */
static PyObject *cell_normals(PyObject *self, PyObject *args) {
    PyObject *o_v, *o_n;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &o_v, &o_n)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t m = 0;
    const double *v = take(&held, o_v, 'd', -1, 0, "vertices", &m);
    m /= 2;
    double *n = v ? take(&held, o_n, 'd', 2 * m, 1, "out_normals", NULL) : NULL;
    if (!n) {
        release_all(&held);
        return NULL;
    }
    for (Py_ssize_t k = 0; k < m; k++) {
        const Py_ssize_t j = k + 1 < m ? k + 1 : 0;
        const double tx = v[2 * j] - v[2 * k], ty = v[2 * j + 1] - v[2 * k + 1];
        double length = sqrt(ty * ty + tx * tx);
        length = length > 0 ? length : 1.0;
        n[2 * k] = -ty / length;
        n[2 * k + 1] = tx / length;
    }
    release_all(&held);
    Py_RETURN_NONE;
}

/* cell_interval(vertices, normals, origin_x, origin_y, rates) -> (t_lo, t_hi)
 *
 * ConvexCell.line_interval: with s_k = (o − v_k)·n_k and the rates r_k = n_k·d (the caller's matrix product),
 * each edge with r_k < −1e-15 bounds t ≤ s_k/−r_k and each with r_k > 1e-15 bounds t ≥ −s_k/r_k; the
 * interval is widened to hold 0 (Python's min and max: the first of equal values).
 */
static PyObject *cell_interval(PyObject *self, PyObject *args) {
    PyObject *o_v, *o_n, *o_r;
    double ox, oy;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOddO", &o_v, &o_n, &ox, &oy, &o_r)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t m = 0;
    const double *rate = take(&held, o_r, 'd', -1, 0, "rates", &m);
    const double *v = rate ? take(&held, o_v, 'd', 2 * m, 0, "vertices", NULL) : NULL;
    const double *n = v ? take(&held, o_n, 'd', 2 * m, 0, "normals", NULL) : NULL;
    if (!n) {
        release_all(&held);
        return NULL;
    }
    double lo = -INFINITY, hi = INFINITY;
    for (Py_ssize_t k = 0; k < m; k++) {
        const double side = (ox - v[2 * k]) * n[2 * k] + (oy - v[2 * k + 1]) * n[2 * k + 1];
        if (rate[k] < -1e-15) {
            const double bound = side / -rate[k];
            hi = bound < hi ? bound : hi;
        } else if (rate[k] > 1e-15) {
            const double bound = -side / rate[k];
            lo = bound > lo ? bound : lo;
        }
    }
    release_all(&held);
    return Py_BuildValue("(dd)", 0.0 < lo ? 0.0 : lo, 0.0 > hi ? 0.0 : hi);
}

/* cell_project(vertices, normals, q_x, q_y) -> (x, y) or None
 *
 * ConvexCell.project: None when q is inside ((q − v_k)·n_k ≥ 0 for every edge), else the nearest of the
 * per-edge nearest points v_k + clip((q − v_k)·e / ‖e‖², 0, 1) e, e = v_{k+1} − v_k (the first on ties).
 */
static PyObject *cell_project(PyObject *self, PyObject *args) {
    PyObject *o_v, *o_n;
    double qx, qy;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdd", &o_v, &o_n, &qx, &qy)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t m = 0;
    const double *v = take(&held, o_v, 'd', -1, 0, "vertices", &m);
    m /= 2;
    const double *n = v ? take(&held, o_n, 'd', 2 * m, 0, "normals", NULL) : NULL;
    if (!n) {
        release_all(&held);
        return NULL;
    }
    int inside = 1;
    for (Py_ssize_t k = 0; k < m && inside; k++) {
        inside = (qx - v[2 * k]) * n[2 * k] + (qy - v[2 * k + 1]) * n[2 * k + 1] >= 0;
    }
    if (inside) {
        release_all(&held);
        Py_RETURN_NONE;
    }
    double best = INFINITY, bx = qx, by = qy;
    for (Py_ssize_t k = 0; k < m; k++) {
        const Py_ssize_t j = k + 1 < m ? k + 1 : 0;
        const double xk = v[2 * k], yk = v[2 * k + 1];
        const double ex = v[2 * j] - xk, ey = v[2 * j + 1] - yk;
        const double denom = ex * ex + ey * ey;
        double t = ((qx - xk) * ex + (qy - yk) * ey) / (denom > 0 ? denom : 1.0);
        t = 0.0 > t ? 0.0 : t;
        t = 1.0 < t ? 1.0 : t;
        const double cx = xk + t * ex, cy = yk + t * ey;
        const double d2 = (cx - qx) * (cx - qx) + (cy - qy) * (cy - qy);
        if (d2 < best) {
            best = d2;
            bx = cx;
            by = cy;
        }
    }
    release_all(&held);
    return Py_BuildValue("(dd)", bx, by);
}

/* r_conjunction_polygon(x, y, points, normals, p) -> (f, fx, fy, fxx, fxy, fyy)
 *
 * switches.r_conjunction_polygon: the fold of Rvachev's a ∧ b = a + b − (|a|ᵖ + |b|ᵖ)^(1/p) over the
 * half-planes n_k·(x − a_k) with its gradient and Hessian, the Python floats' operations in their order
 * (pow is the C library's, as Python's float power is).
 */
static PyObject *r_conjunction_polygon(PyObject *self, PyObject *args) {
    PyObject *o_pts, *o_n;
    double x, y, p;
    (void)self;
    if (!PyArg_ParseTuple(args, "ddOOd", &x, &y, &o_pts, &o_n, &p)) {
        return NULL;
    }
    Buffers held = {.count = 0};
    Py_ssize_t m = 0;
    const double *pts = take(&held, o_pts, 'd', -1, 0, "points", &m);
    m /= 2;
    const double *nrm = pts ? take(&held, o_n, 'd', 2 * m, 0, "normals", NULL) : NULL;
    if (!nrm || m == 0) {
        if (nrm) {
            PyErr_SetString(PyExc_ValueError, "points: expected at least one half-plane");
        }
        release_all(&held);
        return NULL;
    }
    double f = (x - pts[0]) * nrm[0] + (y - pts[1]) * nrm[1];
    double fx = nrm[0], fy = nrm[1];
    double fxx = 0.0, fxy = 0.0, fyy = 0.0;
    const double pm1 = p - 1.0;
    for (Py_ssize_t k = 1; k < m; k++) {
        const double bx = nrm[2 * k], by = nrm[2 * k + 1];
        const double b = (x - pts[2 * k]) * bx + (y - pts[2 * k + 1]) * by;
        const double a = f;
        const double aa = fabs(a), ab = fabs(b);
        const double big = aa > ab ? aa : ab;
        if (big == 0.0) {
            f = 0.0;
            fx = 0.5 * (fx + bx);
            fy = 0.5 * (fy + by);
            continue;
        }
        const double ra = aa / big, rb = ab / big;
        const double norm = big * pow(pow(ra, p) + pow(rb, p), 1.0 / p);
        const double ta = aa / norm, tb = ab / norm;
        const double sa = a >= 0 ? 1.0 : -1.0, sb = b >= 0 ? 1.0 : -1.0;
        const double ta1 = pow(ta, pm1), tb1 = pow(tb, pm1);
        const double wa = 1.0 - sa * ta1, wb = 1.0 - sb * tb1;
        const double caa = ta > 0 ? -pm1 / norm * (ta1 / ta - ta1 * ta1) : 0.0;
        const double cbb = tb > 0 ? -pm1 / norm * (tb1 / tb - tb1 * tb1) : 0.0;
        const double cab = pm1 / norm * sa * sb * ta1 * tb1;
        const double gxx = wa * fxx + caa * fx * fx + cab * 2.0 * fx * bx + cbb * bx * bx;
        const double gxy = wa * fxy + caa * fx * fy + cab * (fx * by + fy * bx) + cbb * bx * by;
        const double gyy = wa * fyy + caa * fy * fy + cab * 2.0 * fy * by + cbb * by * by;
        f = a + b - norm;
        const double nfx = wa * fx + wb * bx, nfy = wa * fy + wb * by;
        fx = nfx;
        fy = nfy;
        fxx = gxx;
        fxy = gxy;
        fyy = gyy;
    }
    release_all(&held);
    return Py_BuildValue("(dddddd)", f, fx, fy, fxx, fxy, fyy);
}

static PyMethodDef methods[] = {
    {"ray_hits", ray_hits, METH_VARARGS, "Range readings of a scan against candidate edges and disks."},
    {"polygon_distances", polygon_distances, METH_VARARGS, "Signed distances and gradients to stacked polygons."},
    {"model_obstacle_points", model_obstacle_points, METH_VARARGS, "Nearest points of the model obstacles."},
    {"disk_terms", disk_terms, METH_VARARGS, "The disks' elementwise scan terms."},
    {"barrier_rows", barrier_rows, METH_VARARGS, "The safety filter's barrier values and gradients."},
    {"cell_and_cuts", cell_and_cuts, METH_VARARGS, "The local free space's disk polygon and cuts."},
    {"cell_normals", cell_normals, METH_VARARGS, "A convex cell's inward unit edge normals."},
    {"cell_interval", cell_interval, METH_VARARGS, "A convex cell's chord interval along a line."},
    {"cell_project", cell_project, METH_VARARGS, "Euclidean projection on a convex cell (None inside)."},
    {"r_conjunction_polygon", r_conjunction_polygon, METH_VARARGS, "Rvachev's conjunction over a polygon's sides."},
    {"clip_convex", clip_convex, METH_VARARGS, "Sutherland–Hodgman clip of a convex polygon by s >= 0."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_kernels", "Compiled loops of the control period.", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernels(void) {
    return PyModule_Create(&module);
}
