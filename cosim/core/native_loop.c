/* The fixed-step tick of cosim/core/coupling.py (FixedStep.ticks) for the stretches of
 * ticks where only native components are due: Co-Simulation FMUs (FMI 2.0 and 3.0)
 * called through the function pointers fmpy loaded, connections copied or through
 * gains and offsets, the recorder's rows written here. cosim/core/native.py builds the
 * tables and hands the run back to Python at the first tick something of Python is due,
 * and at every event (a refused call, the end an FMU asks for, an output that is not
 * finite) at the very call it happened, so that Python raises or goes on exactly as its
 * own loop would.
 *
 * The same bits as the Python loop: the same calls with the same doubles in the same
 * order, the time of a step in the same operations (built with -ffp-contract=off, no
 * fast math), a gain as factor * x + offset. */

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef int (*io2_t)(void *, const unsigned int *, size_t, void *);
typedef int (*io3_t)(void *, const uint32_t *, size_t, void *, size_t);
typedef int (*step2_t)(void *, double, double, int);
typedef int (*step3_t)(void *, double, double, bool, bool *, bool *, bool *, double *);

/* how a step's time is reckoned (FixedStep and cosim.core.ticks.NanosecondClock) */
enum { CLOCK_T0_ZERO = 0, CLOCK_T0 = 1, CLOCK_NS = 2 };
/* a group of ports moved in one call, as cosim/fmi/instance.py groups them by type */
enum { REAL = 0, INTEGER = 1, BOOLEAN = 2 };

typedef struct {
    int64_t kind;
    void *fn;                /* Set/Get of the type */
    const uint32_t *vr;
    int64_t nvr, nv;         /* value references, values (an FMI 3 array counts each) */
    int64_t n;               /* ports */
    const int64_t *ports;    /* the port of each entry */
    const int64_t *pos;      /* outputs: the entry's position among the values */
    int64_t identity;        /* Reals only, entry j port j value j: no copy */
    double lo, hi;           /* an integer input's range */
} Group;

typedef struct {
    int fmi;                 /* 2 or 3 */
    int feedthrough;         /* outputs read before the step (the sample instant) */
    int clock;
    int64_t period;          /* in ticks */
    void *instance;
    void *step;
    int64_t in0, nin, out0, nout;   /* its groups */
    double t0, h;
    int64_t t0_ns, h_ns;
    int64_t out, in, y;      /* offsets in the value table: published, delivered, read */
    int64_t n_ports_out;
    int64_t conn0, nconn;    /* its inputs' connections */
    bool *terminate;         /* FMI 3's terminateSimulation flag (the component's own) */
    int64_t pending;         /* a plant's read outputs wait for their tick */
    int64_t python;          /* stepped by Python, entered at its phase (EV_PYTHON) */
    int64_t set_at_step;     /* a plant's inputs set at its step, not at its delivery
                                (an isolated FMU's child sets them there) */
} Comp;

typedef struct {
    int64_t dst, src;        /* offsets in the value table */
    int64_t mod0, nmod;      /* gains a * x + b, in order */
} Conn;

typedef struct {
    double *v;               /* every component's outputs, inputs and read outputs */
    Comp *comps;
    Conn *conns;
    double *mods;            /* (a, b) pairs */
    Group *groups;
    double *dbuf;            /* scratch for a group's values */
    int32_t *ibuf;
    const int64_t *ft;       /* the native components stepped with feedthrough, in order */
    int64_t nft;
    const int64_t *pl;       /* the native plants, in order */
    int64_t npl;
    const int64_t *cols;     /* the recorder's columns: offsets in the value table */
    int64_t ncols, decimation;
    double *rows;
    int64_t *row_ticks;
    int64_t nrows, max_rows;
    volatile int64_t *watch; /* before every call: tick, component, call, a count; after
                                a row the rows held (a page the master reads when the
                                process dies or hangs) */
} Loop;

/* the calls a watch names */
enum { CALL_SET = 1, CALL_GET = 2, CALL_STEP = 3 };

static void mark(const Loop *L, int64_t k, int64_t comp, int64_t call) {
    volatile int64_t *w = L->watch;
    w[0] = k; w[1] = comp; w[2] = call; w[3] += 1;
}

/* what stopped a stretch before its end */
enum { EV_NONE = 0, EV_SET = 1, EV_GET = 2, EV_STEP = 3, EV_TERMINATE = 4,
       EV_NONFINITE = 5, EV_ROWS = 6, EV_CONVERT = 7, EV_PYTHON = 8 };

typedef struct {
    int64_t code, tick, phase, comp, status, port;
} Event;

static void deliver(const Loop *L, const Comp *c) {
    double *v = L->v;
    for (int64_t j = c->conn0; j < c->conn0 + c->nconn; j++) {
        const Conn *cn = &L->conns[j];
        double x = v[cn->src];
        for (int64_t m = cn->mod0; m < cn->mod0 + cn->nmod; m++)
            x = L->mods[2 * m] * x + L->mods[2 * m + 1];
        v[cn->dst] = x;
    }
}

static int call_io(const Comp *c, const Group *g, void *values) {
    if (c->fmi == 2) return ((io2_t)g->fn)(c->instance, g->vr, (size_t)g->nvr, values);
    return ((io3_t)g->fn)(c->instance, g->vr, (size_t)g->nvr, values, (size_t)g->nv);
}

/* The inputs set, a call a group (CoSimulationFMU._push_inputs): *group is the group
 * of a failed call or of a value the type does not hold (EV_CONVERT, which Python's
 * own conversion then raises). */
static int64_t set_inputs(const Loop *L, const Comp *c, int64_t *status, int64_t *group) {
    const double *w = L->v + c->in;
    for (int64_t i = c->in0; i < c->in0 + c->nin; i++) {
        const Group *g = &L->groups[i];
        void *values;
        if (g->kind == REAL) {
            if (g->identity) {
                values = (void *)w;
            } else {
                for (int64_t j = 0; j < g->n; j++) L->dbuf[j] = w[g->ports[j]];
                values = L->dbuf;
            }
        } else {
            for (int64_t j = 0; j < g->n; j++) {
                const double x = w[g->ports[j]];
                if (g->kind == BOOLEAN) {
                    L->ibuf[j] = x != 0.0;
                    continue;
                }
                const double r = isfinite(x) ? nearbyint(x) : x;  /* Python's round() */
                if (!(r >= g->lo && r <= g->hi)) { *group = i; return EV_CONVERT; }
                L->ibuf[j] = (int32_t)r;
            }
            values = L->ibuf;
        }
        const int s = call_io(c, g, values);
        if (s > 1) { *status = s; *group = i; return EV_SET; }
    }
    return EV_NONE;
}

/* The outputs read into the component's y, a call a group (_pull_outputs). */
static int64_t get_outputs(const Loop *L, const Comp *c, int64_t *status, int64_t *group) {
    double *y = L->v + c->y;
    for (int64_t i = c->out0; i < c->out0 + c->nout; i++) {
        const Group *g = &L->groups[i];
        void *values = g->kind == REAL ? (g->identity ? (void *)y : (void *)L->dbuf)
                                       : (void *)L->ibuf;
        const int s = call_io(c, g, values);
        if (s > 1) { *status = s; *group = i; return EV_GET; }
        if (g->kind == REAL && g->identity) continue;
        for (int64_t j = 0; j < g->n; j++)
            y[g->ports[j]] = g->kind == REAL ? L->dbuf[g->pos[j]] : (double)L->ibuf[g->pos[j]];
    }
    return EV_NONE;
}

static int do_step(const Comp *c, int64_t k, int64_t n) {
    double t, dt;
    if (c->clock == CLOCK_NS) {
        const int64_t a = c->t0_ns + k * c->h_ns, b = c->t0_ns + (k + n) * c->h_ns;
        t = (double)a / 1e9;
        dt = (double)b / 1e9 - t;
    } else {
        t = c->t0 + (double)k * c->h;
        dt = c->clock == CLOCK_T0_ZERO ? (double)n * c->h
                                       : (c->t0 + (double)(k + n) * c->h) - t;
    }
    if (c->fmi == 2) return ((step2_t)c->step)(c->instance, t, dt, 1);
    bool event = false, early = false;
    double last = 0.0;
    return ((step3_t)c->step)(c->instance, t, dt, true, &event, c->terminate, &early, &last);
}

static int64_t nonfinite(const Loop *L, const Comp *c) {
    const double *y = L->v + c->y;
    for (int64_t i = 0; i < c->n_ports_out; i++)
        if (!isfinite(y[i])) return i;
    return -1;
}

static int64_t stop_at(Event *ev, int64_t code, int64_t k, int64_t phase, int64_t comp,
                       int64_t status, int64_t port) {
    ev->code = code; ev->tick = k; ev->phase = phase; ev->comp = comp;
    ev->status = status; ev->port = port;
    return k;
}

/* A component's step as FixedStep.stepper and CoSimulationFMU.do_step make it: for one
 * with feedthrough, the outputs read, then the step; for a plant the step, then the
 * outputs read. Returns an event code, EV_NONE if all went well (*port: the group of a
 * failed read, the port of an output that is not finite). */
static int64_t step_comp(const Loop *L, Comp *c, int64_t i, int64_t k, int64_t *status,
                         int64_t *port) {
    int64_t e;
    if (c->feedthrough) {
        mark(L, k, i, CALL_GET);
        if ((e = get_outputs(L, c, status, port)) != EV_NONE) return e;
    }
    mark(L, k, i, CALL_STEP);
    const int s = do_step(c, k, c->period);
    if (s > 1) { *status = s; return EV_STEP; }
    if (c->terminate && *c->terminate) { *status = s; return EV_TERMINATE; }
    if (!c->feedthrough) {
        mark(L, k, i, CALL_GET);
        if ((e = get_outputs(L, c, status, port)) != EV_NONE) return e;
    }
    const int64_t bad = nonfinite(L, c);
    if (bad >= 0) { *port = bad; return EV_NONFINITE; }
    return EV_NONE;
}

/* The phases of a tick, as FixedStep.ticks orders them: 0 the plants' outputs of this
 * tick published; 1 + j the j-th component with feedthrough delivered and stepped
 * (one that Python steps is handed to Python there: EV_PYTHON); 1 + nft + j the j-th
 * plant delivered; 1 + nft + npl the recorder; 2 + nft + npl + j the j-th plant
 * stepped. */
int64_t cosim_native_run(Loop *L, int64_t k0, int64_t k1, int64_t phase0, Event *ev) {
    const int64_t nft = L->nft, npl = L->npl;
    const int64_t p_rec = 1 + nft + npl, p_step = p_rec + 1;
    double *v = L->v;
    ev->code = EV_NONE;
    for (int64_t k = k0; k < k1; k++) {
        const int64_t from = k == k0 ? phase0 : 0;
        if (from == 0) {
            for (int64_t j = 0; j < npl; j++) {
                Comp *c = &L->comps[L->pl[j]];
                if (c->pending && k % c->period == 0) {
                    memcpy(v + c->out, v + c->y, (size_t)c->n_ports_out * sizeof(double));
                    c->pending = 0;
                }
            }
        }
        for (int64_t j = from > 1 ? from - 1 : 0; j < nft; j++) {
            Comp *c = &L->comps[L->ft[j]];
            if (k % c->period) continue;
            if (c->python) return stop_at(ev, EV_PYTHON, k, 1 + j, L->ft[j], 0, -1);
            deliver(L, c);
            int64_t status = 0, port = -1;
            mark(L, k, L->ft[j], CALL_SET);
            int64_t e = set_inputs(L, c, &status, &port);
            if (e != EV_NONE) return stop_at(ev, e, k, 1 + j, L->ft[j], status, port);
            e = step_comp(L, c, L->ft[j], k, &status, &port);
            if (e != EV_NONE) return stop_at(ev, e, k, 1 + j, L->ft[j], status, port);
            memcpy(v + c->out, v + c->y, (size_t)c->n_ports_out * sizeof(double));
        }
        if (from <= p_rec) {
            for (int64_t j = from > 1 + nft ? from - 1 - nft : 0; j < npl; j++) {
                Comp *c = &L->comps[L->pl[j]];
                if (k % c->period) continue;
                deliver(L, c);
                if (c->set_at_step) continue;
                int64_t status = 0, port = -1;
                mark(L, k, L->pl[j], CALL_SET);
                const int64_t e = set_inputs(L, c, &status, &port);
                if (e != EV_NONE) return stop_at(ev, e, k, 1 + nft + j, L->pl[j], status, port);
            }
            if (L->max_rows && k % L->decimation == 0) {
                if (L->nrows == L->max_rows)  /* full: Python takes the rows, then on */
                    return stop_at(ev, EV_ROWS, k, p_rec, -1, 0, -1);
                double *row = L->rows + L->nrows * L->ncols;
                for (int64_t i = 0; i < L->ncols; i++) row[i] = v[L->cols[i]];
                L->row_ticks[L->nrows++] = k;
                L->watch[4] = L->nrows;
            }
        }
        for (int64_t j = from > p_step ? from - p_step : 0; j < npl; j++) {
            Comp *c = &L->comps[L->pl[j]];
            if (k % c->period) continue;
            int64_t status = 0, port = -1;
            int64_t e = EV_NONE;
            if (c->set_at_step) {
                mark(L, k, L->pl[j], CALL_SET);
                e = set_inputs(L, c, &status, &port);
            }
            if (e == EV_NONE) e = step_comp(L, c, L->pl[j], k, &status, &port);
            if (e != EV_NONE) return stop_at(ev, e, k, p_step + j, L->pl[j], status, port);
            c->pending = 1;
        }
    }
    return k1;
}
