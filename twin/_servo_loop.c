/* The twin's servo loop compiled: a stretch of analog-board events in one call
 * (thesis §3.1 the board, ch. 5 its channels, §4.2/§4.5 identification mode).
 *
 * `Loop.run(first, period, count)` does what `twin.arm.Arm.servo_stepper`'s Python
 * reference does with the analog board's `servo_function`: step `first` timesteps, then
 * `count` times read the three pots, evaluate the three servo channels
 * (`twin.analog_board.ServoChannel.update`), clip and set the drives, and step `period`
 * timesteps more before the next evaluation; with the static-friction grid updates of
 * twin-side addition 3 before the timesteps they fall on and the damage latch of
 * addition 1 after each stretch of steps. The same double operations in the same order as
 * the Python (built with -O2 -ffp-contract=off: no fused multiply-adds), so the results
 * are the Python path's bit for bit (tests/test_servo_loop.py compares them with ==).
 *
 * `Loop.step(n)` and `Loop.set_drives(body, shoulder, elbow)` are `twin.arm.Arm.step` and
 * `Arm.set_armature_voltages` (their Python reference is the arm's own): the timesteps
 * one by one with the static-friction grid updates before those they fall on and the
 * damage latch after them; the three drives clipped to their ctrlrange. A Loop built
 * without channels (the arm's own) has these two and no `run`.
 *
 * `Loop.ramp(i, sign, dv, count, move)` and `Loop.record(i, t, y, ...)` are
 * `twin.arm.Arm.ramp_until_moved` and `Arm.record_pot` (lab.characterise's breakaway ramp
 * and open-loop step record, their Python reference the arm's own): the drive set and one
 * timestep taken as `set_drives` and `step(1)` do, then the joint's angle or pot read, each
 * timestep, in one call (docs/decisions.md#compiled-bench-drives).
 *
 * `Loop.sweep(n, stop, nb, period, ad, da, dac_codes, dac_volts, plan)` serves the board's
 * events and the Lab Master timer's (twin.sweep_loop, docs/decisions.md#compiled-sweeps)
 * before step `stop`, as the scheduler's passes do (twin.system.Twin.advance): at one step
 * the timer's event (LabMaster.timer_event: the A/D conversion of a DC joint's pot, the
 * gripper pot or an unconnected channel, then the D/A write), then the board's; the steps
 * between events as the passes make them, the damage latch after each. The sweeps'
 * state is read from and written back to the Lab Master's own objects.
 *
 * `mj_step` is the wheel's libmujoco's own, its address handed over from `ctypes` by
 * `twin.servo_loop`, called on the same mjModel/mjData the Python bindings hold; as the
 * bindings' `mj_step` does, the stepping runs without the GIL and a MuJoCo error is caught
 * through a thread-local log handler and raised as `mujoco.FatalError` (the arm is then in
 * the state of the failed step; the stretch's counters and channel states are not stored).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>

#ifndef SERVO_LOOP_SHA256
#define SERVO_LOOP_SHA256 "unknown"
#endif

/* MuJoCo's log message (include/mujoco/mjtype.h of MuJoCo 4, mjLogMessage): the level,
 * subject and func are read. twin.servo_loop checks LOG_ERROR against the bindings'. */
typedef struct {
    int level;
    int topic;
    char subject[1024];
    const char *body;
    const char *func;
    const char *file;
    int line;
    int timestamp;
} LogMessage;

#define LOG_ERROR 3 /* mjLOG_ERROR */

typedef void (*step_fn)(const void *m, void *d);
typedef void (*log_fn)(const LogMessage *msg);
typedef log_fn (*set_tls_fn)(log_fn handler);
typedef log_fn (*get_global_fn)(void);

/* One DC joint's static-friction row (Arm._static_rows). */
typedef struct {
    Py_ssize_t qadr, badr, cadr;
    double base, centre, edge, inv_flank, rise, ratio;
} StaticRow;

/* One servo channel's parameters and state for a stretch (ServoChannel's fields). */
typedef struct {
    int identification;
    Py_ssize_t id_dac; /* the Lab Master DAC its identification path reads */
    double id_gain, id_dac_v, qp, qn, gain, r, r1, a, a1, x, ref;
    double e, u, v; /* error_v, amplified_v, armature_v of the last evaluation */
} Channel;

/* A stretch's arguments and the arm's counters it reads and returns. */
typedef struct {
    long s, period, count, left;
    double threshold;
    int damaged;
    void *sweeps; /* Loop.sweep's state (Sweeps), NULL otherwise */
    void *drive;  /* Loop.ramp's and Loop.record's (Drive), NULL otherwise */
} Work;

/* The Python objects a Loop keeps alive, by index in Loop.kept. */
enum { K_ARM, K_MODEL, K_DATA, K_CHANNELS, K_REFS, K_DACS, K_FATAL, N_KEPT };

typedef struct {
    PyObject_HEAD
    PyObject *kept[N_KEPT];
    const void *m;
    void *d;
    step_fn step;
    set_tls_fn set_tls;
    get_global_fn get_global;
    double *qpos, *ctrl, *sensor, *bias;
    Py_ssize_t qadr[3], cadr[3], tension;
    long chunk;
    double mid[3], pot_gain[3], lo[3], hi[3];
    StaticRow rows[3];
} Loop;

static PyObject *S_ident, *S_id_gain, *S_id_dac, *S_qp, *S_qn, *S_gain, *S_r, *S_r1, *S_a,
    *S_a1, *S_x, *S_e, *S_u, *S_v, *S_left, *S_threshold, *S_damaged, *S_next_k, *S_interval,
    *S_n, *S_buffer, *S_index, *S_channel, *S_cyclic;

static _Thread_local jmp_buf error_jump;
static _Thread_local char error_text[1100];
static _Thread_local log_fn forward_handler;

static void on_log(const LogMessage *msg) {
    if (msg->level != LOG_ERROR) {
        if (forward_handler != NULL) forward_handler(msg);
        return;
    }
    if (msg->func != NULL)
        snprintf(error_text, sizeof error_text, "%s: %s", msg->func, msg->subject);
    else
        snprintf(error_text, sizeof error_text, "%s", msg->subject);
    longjmp(error_jump, 1);
}

/* Twin-side addition 3 (Arm._update_static_friction): each DC motor's LuGre static level
 * from its joint angle, the Coulomb level in proportion. */
static void update_static(const Loop *L) {
    for (int k = 0; k < 3; k++) {
        const StaticRow *w = &L->rows[k];
        double u = L->qpos[w->qadr] - w->centre;
        double x = (w->edge - (u >= 0.0 ? u : -u)) * w->inv_flank;
        double level;
        if (x <= 0.0)
            level = w->base;
        else if (x >= 1.0)
            level = w->base + w->rise;
        else
            level = w->base + w->rise * x * x * (3.0 - 2.0 * x);
        L->bias[w->badr] = level;
        L->bias[w->cadr] = level * w->ratio;
    }
}

/* ServoChannel.update: one board period of one channel; returns the armature voltage. */
static double channel_update(Channel *c, double pot_v) {
    double qp = c->qp, qn = c->qn;
    if (c->identification) {
        double u = c->id_gain * c->id_dac_v;
        double v = u > qp ? qp : (u < qn ? qn : u);
        c->e = 0.0;
        c->u = v;
        c->v = v;
        return v;
    }
    double e = c->ref - pot_v;
    double u = c->gain * e;
    u = u > qp ? qp : (u < qn ? qn : u);
    double x = c->x;
    double w = c->r * u + c->r1 * x;
    c->x = c->a * x + c->a1 * u;
    double v = w > qp ? qp : (w < qn ? qn : w);
    c->e = e;
    c->u = u;
    c->v = v;
    return v;
}

/* One board event: the three pots read, the channels evaluated, the drives set. */
static inline void board_event(const Loop *L, Channel *ch) {
    for (int j = 0; j < 3; j++) {
        double p = (L->qpos[L->qadr[j]] - L->mid[j]) * L->pot_gain[j];
        double v = channel_update(&ch[j], p);
        L->ctrl[L->cadr[j]] = v < L->lo[j] ? L->lo[j] : (v > L->hi[j] ? L->hi[j] : v);
    }
}

/* `n` timesteps one by one, the static-friction grid update before each it falls on
 * (`left`: timesteps until the next, as Arm.step counts them); returns `left` after. */
static inline long grid_steps(const Loop *L, long n, long left) {
    for (long i = 0; i < n; i++) {
        if (left == 0) {
            update_static(L);
            left = L->chunk;
        }
        L->step(L->m, L->d);
        left -= 1;
    }
    return left;
}

/* The stepping and evaluations of a stretch (no Python object touched: runs without the
 * GIL); the counters come in and go back out through *wk. */
static __attribute__((noinline)) void stretch(const Loop *L, Channel *ch, Work *wk) {
    long s = wk->s, left = wk->left;
    const double threshold = wk->threshold;
    int damaged = 0;
    for (long k = 0; k < wk->count; k++) {
        left = grid_steps(L, s, left);
        if (s > 0 && L->sensor[L->tension] > threshold) damaged = 1;
        board_event(L, ch);
        s = wk->period;
    }
    wk->left = left;
    wk->damaged = damaged;
}

static int get_double(PyObject *obj, PyObject *name, double *out) {
    PyObject *v = PyObject_GetAttr(obj, name);
    if (v == NULL) return -1;
    *out = PyFloat_AsDouble(v);
    Py_DECREF(v);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

static int get_item(PyObject *seq, Py_ssize_t i, double *out) {
    PyObject *v = PySequence_GetItem(seq, i);
    if (v == NULL) return -1;
    *out = PyFloat_AsDouble(v);
    Py_DECREF(v);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

/* A channel's parameters and state, and the references and DAC volts it reads. */
static int load_channel(const Loop *L, int j, Channel *c) {
    PyObject *obj = PyTuple_GET_ITEM(L->kept[K_CHANNELS], j);
    PyObject *flag = PyObject_GetAttr(obj, S_ident);
    if (flag == NULL) return -1;
    c->identification = PyObject_IsTrue(flag);
    Py_DECREF(flag);
    if (c->identification < 0) return -1;
    PyObject *dac = PyObject_GetAttr(obj, S_id_dac);
    if (dac == NULL) return -1;
    Py_ssize_t k = PyNumber_AsSsize_t(dac, PyExc_IndexError);
    Py_DECREF(dac);
    if (k == -1 && PyErr_Occurred()) return -1;
    c->id_dac = k;
    if (get_item(L->kept[K_DACS], k, &c->id_dac_v) || get_item(L->kept[K_REFS], j, &c->ref))
        return -1;
    if (get_double(obj, S_id_gain, &c->id_gain) || get_double(obj, S_qp, &c->qp) ||
        get_double(obj, S_qn, &c->qn) || get_double(obj, S_gain, &c->gain) ||
        get_double(obj, S_r, &c->r) || get_double(obj, S_r1, &c->r1) ||
        get_double(obj, S_a, &c->a) || get_double(obj, S_a1, &c->a1) ||
        get_double(obj, S_x, &c->x))
        return -1;
    return 0;
}

static int set_double(PyObject *obj, PyObject *name, double value) {
    PyObject *v = PyFloat_FromDouble(value);
    if (v == NULL) return -1;
    int rc = PyObject_SetAttr(obj, name, v);
    Py_DECREF(v);
    return rc;
}

/* The channels' state after the last evaluation, back into the channel objects. */
static int store_channel(const Loop *L, int j, const Channel *c) {
    PyObject *obj = PyTuple_GET_ITEM(L->kept[K_CHANNELS], j);
    if (!c->identification && set_double(obj, S_x, c->x)) return -1;
    return set_double(obj, S_e, c->e) || set_double(obj, S_u, c->u) ||
                   set_double(obj, S_v, c->v)
               ? -1
               : 0;
}

/* The arm's grid position and damage latch after a stretch (Arm._static_left, _damaged). */
static int store_arm(const Loop *L, const Work *wk) {
    PyObject *left = PyLong_FromLong(wk->left);
    if (left == NULL) return -1;
    int rc = PyObject_SetAttr(L->kept[K_ARM], S_left, left);
    Py_DECREF(left);
    if (rc == 0 && wk->damaged) rc = PyObject_SetAttr(L->kept[K_ARM], S_damaged, Py_True);
    return rc;
}

typedef void (*work_fn)(const Loop *L, Channel *ch, Work *wk);

/* work(L, ch, wk) without the GIL and with MuJoCo's errors caught, as the bindings'
 * mj_step runs; -1 with the error set on a failure (the arm is then in the state of the
 * failed step, as after the bindings' error). */
static int guarded(const Loop *L, work_fn work, Channel *ch, Work *wk) {
    int failed = 0;
    Py_BEGIN_ALLOW_THREADS
    log_fn prev = L->set_tls(on_log);
    log_fn old_forward = forward_handler;
    forward_handler = prev != NULL ? prev : L->get_global();
    if (setjmp(error_jump) == 0)
        work(L, ch, wk);
    else
        failed = 1;
    forward_handler = old_forward;
    L->set_tls(prev);
    Py_END_ALLOW_THREADS
    if (failed && !PyErr_Occurred()) /* a Python callback's own exception stays raised */
        PyErr_SetString(L->kept[K_FATAL], error_text);
    return failed ? -1 : 0;
}

/* The arm's grid position and damage threshold (Arm._static_left, damage_threshold_n). */
static int load_arm(const Loop *L, Work *wk) {
    PyObject *left = PyObject_GetAttr(L->kept[K_ARM], S_left);
    if (left == NULL) return -1;
    wk->left = PyLong_AsLong(left);
    Py_DECREF(left);
    if (wk->left == -1 && PyErr_Occurred()) return -1;
    wk->damaged = 0;
    return get_double(L->kept[K_ARM], S_threshold, &wk->threshold);
}

static int start_work(Loop *L, PyObject *const *args, Py_ssize_t nargs, Work *wk) {
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "run(first, period, count) takes three integers");
        return -1;
    }
    wk->s = PyLong_AsLong(args[0]);
    wk->period = PyLong_AsLong(args[1]);
    wk->count = PyLong_AsLong(args[2]);
    if (PyErr_Occurred()) return -1;
    if (wk->s < 0 || wk->period < 1 || wk->count < 0) {
        PyErr_Format(PyExc_ValueError,
                     "need first >= 0, period >= 1, count >= 0, got (%ld, %ld, %ld)", wk->s,
                     wk->period, wk->count);
        return -1;
    }
    return load_arm(L, wk);
}

/* Timesteps one by one, the static-friction grid update before each it falls on
 * (Arm.step; no Python object touched), then the damage latch. */
static __attribute__((noinline)) void steps(const Loop *L, Channel *ch, Work *wk) {
    (void)ch;
    wk->left = grid_steps(L, wk->s, wk->left);
    wk->damaged = L->sensor[L->tension] > wk->threshold;
}

/* Loop.step(n): Arm.step's n timesteps. */
static PyObject *Loop_step(Loop *L, PyObject *const *args, Py_ssize_t nargs) {
    Work wk;
    if (nargs != 1) {
        PyErr_SetString(PyExc_TypeError, "step(n) takes one integer");
        return NULL;
    }
    wk.s = PyLong_AsLong(args[0]);
    if (wk.s == -1 && PyErr_Occurred()) return NULL;
    if (wk.s < 1) {
        PyErr_Format(PyExc_ValueError, "n must be a positive number of steps, got %ld", wk.s);
        return NULL;
    }
    if (load_arm(L, &wk) || guarded(L, steps, NULL, &wk) || store_arm(L, &wk)) return NULL;
    Py_RETURN_NONE;
}

/* Loop.set_drives(body, shoulder, elbow): Arm.set_armature_voltages, each volt clipped to
 * its drive's ctrlrange; nothing is written unless all three are numbers. */
static PyObject *Loop_set_drives(Loop *L, PyObject *const *args, Py_ssize_t nargs) {
    double v[3];
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "set_drives(body, shoulder, elbow) takes three volts");
        return NULL;
    }
    for (int j = 0; j < 3; j++) {
        v[j] = PyFloat_AsDouble(args[j]);
        if (v[j] == -1.0 && PyErr_Occurred()) return NULL;
    }
    for (int j = 0; j < 3; j++)
        L->ctrl[L->cadr[j]] = v[j] < L->lo[j] ? L->lo[j] : (v[j] > L->hi[j] ? L->hi[j] : v[j]);
    Py_RETURN_NONE;
}

/* ---- Loop.ramp, Loop.record: lab.characterise's timestep-by-timestep drives ------- */

/* One drive experiment on DC joint j (Arm.ramp_until_moved, Arm.record_pot). */
typedef struct {
    Py_ssize_t j;
    long sign, count, reached; /* ramp's direction (+1/-1); timesteps at most; the last one */
    double dv, bound;          /* ramp: volts per timestep; ramp: move (rad), record: pot (V) */
    double direction;          /* record: the bound's sign (-1.0, 0.0, 1.0) */
    double time, dt, t0;       /* record: MuJoCo's clock, its timestep, the record's origin */
    double *t, *y;             /* record: time and pot samples, written from index 1 */
} Drive;

/* Arm.ramp_until_moved's Python reference: at timestep s the drive sign*s*dv (the other two
 * 0 V, all three clipped as set_drives clips), one timestep as Arm.step, until joint j has
 * moved more than `bound` from where it stood. */
static __attribute__((noinline)) void ramp_steps(const Loop *L, Channel *ch, Work *wk) {
    (void)ch;
    Drive *r = wk->drive;
    const Py_ssize_t adr = L->qadr[r->j];
    const double q0 = L->qpos[adr];
    long left = wk->left;
    int damaged = 0;
    r->reached = 0;
    for (long s = 1; s <= r->count; s++) {
        for (int k = 0; k < 3; k++) {
            double v = k == r->j ? (double)(r->sign * s) * r->dv : 0.0;
            L->ctrl[L->cadr[k]] = v < L->lo[k] ? L->lo[k] : (v > L->hi[k] ? L->hi[k] : v);
        }
        left = grid_steps(L, 1, left);
        if (L->sensor[L->tension] > wk->threshold) damaged = 1;
        if (fabs(L->qpos[adr] - q0) > r->bound) {
            r->reached = s;
            break;
        }
    }
    wk->left = left;
    wk->damaged = damaged;
}

/* Arm.record_pot's Python reference: one timestep as Arm.step, then t[s] the clock less t0
 * and y[s] joint j's pot voltage, until y[s] * direction passes `bound` or s = count. */
static __attribute__((noinline)) void record_steps(const Loop *L, Channel *ch, Work *wk) {
    (void)ch;
    Drive *r = wk->drive;
    const Py_ssize_t adr = L->qadr[r->j];
    const double mid = L->mid[r->j], gain = L->pot_gain[r->j];
    double time = r->time;
    long left = wk->left;
    int damaged = 0;
    r->reached = r->count;
    for (long s = 1; s <= r->count; s++) {
        left = grid_steps(L, 1, left);
        if (L->sensor[L->tension] > wk->threshold) damaged = 1;
        time += r->dt;
        r->t[s] = time - r->t0;
        double v = r->y[s] = (L->qpos[adr] - mid) * gain;
        if (v * r->direction > r->bound) {
            r->reached = s;
            break;
        }
    }
    r->time = time;
    wk->left = left;
    wk->damaged = damaged;
}

/* A drive call's argument count and its joint (the first argument) into r->j. */
static int start_drive(PyObject *const *args, Py_ssize_t nargs, Py_ssize_t n, const char *usage,
                       Drive *r) {
    if (nargs != n) {
        PyErr_Format(PyExc_TypeError, "%s takes %zd arguments, got %zd", usage, n, nargs);
        return -1;
    }
    r->j = PyNumber_AsSsize_t(args[0], PyExc_OverflowError);
    if (r->j == -1 && PyErr_Occurred()) return -1;
    if (r->j < 0 || r->j > 2) {
        PyErr_Format(PyExc_ValueError, "i must be 0 (body), 1 (shoulder) or 2 (elbow), got %zd",
                     r->j);
        return -1;
    }
    return 0;
}

/* Loop.ramp(i, sign, dv, count, move): the timestep the joint moved at, 0 for none. */
static PyObject *Loop_ramp(Loop *L, PyObject *const *args, Py_ssize_t nargs) {
    Drive r;
    Work wk;
    if (start_drive(args, nargs, 5, "ramp(i, sign, dv, count, move)", &r)) return NULL;
    r.sign = PyLong_AsLong(args[1]);
    r.dv = PyFloat_AsDouble(args[2]);
    r.count = PyLong_AsLong(args[3]);
    r.bound = PyFloat_AsDouble(args[4]);
    if (PyErr_Occurred()) return NULL;
    if ((r.sign != 1 && r.sign != -1) || r.count < 0) {
        PyErr_Format(PyExc_ValueError, "need sign +1 or -1 and count >= 0, got (%ld, %ld)",
                     r.sign, r.count);
        return NULL;
    }
    wk.drive = &r;
    if (load_arm(L, &wk) || guarded(L, ramp_steps, NULL, &wk) || store_arm(L, &wk))
        return NULL;
    return PyLong_FromLong(r.reached);
}

/* A writable C-contiguous float64 buffer of at least n doubles. */
static int get_samples(PyObject *obj, Py_buffer *view, Py_ssize_t n) {
    if (PyObject_GetBuffer(obj, view, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS | PyBUF_FORMAT))
        return -1;
    if (view->itemsize != 8 || view->format == NULL || strcmp(view->format, "d") != 0 ||
        view->len < n * 8) {
        PyBuffer_Release(view);
        PyErr_Format(PyExc_ValueError, "the samples need a float64 array of %zd or more", n);
        return -1;
    }
    return 0;
}

/* Loop.record(i, t, y, t0, time, dt, direction, bound, count): (the last timestep, the
 * clock after it). */
static PyObject *Loop_record(Loop *L, PyObject *const *args, Py_ssize_t nargs) {
    Drive r;
    Work wk;
    Py_buffer tv, yv;
    if (start_drive(args, nargs, 9, "record(i, t, y, t0, time, dt, direction, bound, count)", &r))
        return NULL;
    r.t0 = PyFloat_AsDouble(args[3]);
    r.time = PyFloat_AsDouble(args[4]);
    r.dt = PyFloat_AsDouble(args[5]);
    r.direction = PyFloat_AsDouble(args[6]);
    r.bound = PyFloat_AsDouble(args[7]);
    r.count = PyLong_AsLong(args[8]);
    if (PyErr_Occurred()) return NULL;
    if (r.count < 0) {
        PyErr_Format(PyExc_ValueError, "need count >= 0, got %ld", r.count);
        return NULL;
    }
    if (get_samples(args[1], &tv, r.count + 1)) return NULL;
    if (get_samples(args[2], &yv, r.count + 1)) {
        PyBuffer_Release(&tv);
        return NULL;
    }
    r.t = tv.buf, r.y = yv.buf;
    wk.drive = &r;
    int rc = load_arm(L, &wk) || guarded(L, record_steps, NULL, &wk) || store_arm(L, &wk);
    PyBuffer_Release(&tv);
    PyBuffer_Release(&yv);
    if (rc) return NULL;
    return Py_BuildValue("ld", r.reached, r.time);
}

/* ---- Loop.sweep: the Lab Master's acting clocks inside the stretch ---------------- */

#define NEVER_STEP (1L << 62) /* twin.events.NEVER */
#define CODES_HELD 512        /* A/D codes a pass holds before they go to the buffer */
enum { SRC_BODY, SRC_SHOULDER, SRC_ELBOW, SRC_GRIPPER, SRC_NONE }; /* a channel's source */

/* The scheduler's clock, the Lab Master's timer and its two sweeps (twin.labmaster's
 * _AdSweep, _DaSweep) through one call; `on` is `next_k is not None`. */
typedef struct {
    long cur, stop, nb;          /* the step reached, the first not served, the board's next */
    double t0, dt, origin, period, per_volt; /* StepClock; clock origin, period (s); codes/V */
    Py_ssize_t spool;            /* the gripper pot: qpos address, V = (q - lo) * gain */
    double spool_lo, spool_gain;
    int ad_on, da_on, da_cyclic, da_fired, python;
    int da_read;                 /* the channels read the DACs written (their live list) */
    long ad_next, ad_interval, ad_n, ad_len, da_next, da_interval, da_index, da_code;
    const unsigned char *kinds;  /* the source of each listed A/D channel (SRC_*) */
    Py_ssize_t nkinds, ncodes, da_channel;
    const long long *codes;      /* the D/A sweep's codes (0..0xFFF) */
    double da_volts;
    long held[CODES_HELD];       /* A/D codes taken, not yet in the buffer */
    int nheld;
    long boards;                 /* board events served */
} Sweeps;

/* LabMaster.next_event_time then StepClock.step_of: the step of the next acting clock
 * (NEVER_STEP for none) and its time *t. */
static long timer_step(const Sweeps *w, double *t) {
    long k;
    if (w->ad_on && w->da_on)
        k = w->ad_next < w->da_next ? w->ad_next : w->da_next;
    else if (w->ad_on)
        k = w->ad_next;
    else if (w->da_on)
        k = w->da_next;
    else
        return NEVER_STEP;
    *t = w->origin + (double)k * w->period;
    return (long)ceil((*t - w->t0) / w->dt - 1e-6);
}

/* LabMaster.adc of a listed channel's source: the code, or 0 with w->python set when the
 * voltage is not finite (Python's floor raises there: the Python path serves it). */
static long convert(const Loop *L, Sweeps *w, unsigned char kind) {
    double v;
    if (kind == SRC_NONE) return 0; /* unconnected: 0 V */
    if (kind == SRC_GRIPPER)
        v = (L->qpos[w->spool] - w->spool_lo) * w->spool_gain;
    else
        v = (L->qpos[L->qadr[kind]] - L->mid[kind]) * L->pot_gain[kind];
    double c = floor(v * w->per_volt + 0.5);
    if (!isfinite(c)) {
        w->python = 1;
        return 0;
    }
    return c < -2048.0 ? -2048 : (c > 2047.0 ? 2047 : (long)c);
}

/* LabMaster.timer_event(t): the A/D conversion, then the D/A write (the channels reading
 * that DAC see it at once). Returns -1, nothing changed, when Python must serve it. */
static int timer_fire(const Loop *L, Channel *ch, Sweeps *w, double t) {
    long k = (long)floor((t + 0.5 * w->period - w->origin) / w->period + 1e-9);
    if (w->ad_on && w->ad_next <= k) {
        long code = convert(L, w, w->kinds[w->ad_len % w->nkinds]);
        if (w->python) return -1;
        w->held[w->nheld++] = code;
        w->ad_len += 1;
        if (w->ad_len >= w->ad_n)
            w->ad_on = 0;
        else
            w->ad_next += w->ad_interval;
    }
    if (w->da_on && w->da_next <= k) {
        long code = (long)w->codes[w->da_index], sc = code & 0xFFF;
        if (sc & 0x800) sc -= 4096;
        w->da_code = code, w->da_volts = (double)sc / w->per_volt, w->da_fired = 1;
        for (int j = 0; j < 3 && w->da_read; j++)
            if (ch[j].id_dac == w->da_channel) ch[j].id_dac_v = w->da_volts;
        w->da_index += 1;
        if (w->da_index < w->ncodes)
            w->da_next += w->da_interval;
        else if (w->da_cyclic)
            w->da_index = 0, w->da_next += w->da_interval;
        else
            w->da_on = 0;
    }
    return 0;
}

/* The board's and the timer's events before w->stop, in the scheduler's order (at one
 * step the timer's, then the board's), the steps between them as the scheduler's passes
 * make them (the damage latch after each stretch of steps); stops early with a full
 * hold of A/D codes or a conversion for Python. No Python object touched. */
static __attribute__((noinline)) void sweep_stretch(const Loop *L, Channel *ch, Work *wk) {
    Sweeps *w = wk->sweeps;
    long cur = w->cur, nb = w->nb, left = wk->left;
    int damaged = 0;
    for (;;) {
        double t = 0.0;
        long ts = timer_step(w, &t);
        long next = nb < ts ? nb : ts;
        if (next >= w->stop || w->nheld == CODES_HELD) break;
        if (next > cur) {
            left = grid_steps(L, next - cur, left);
            cur = next;
            if (L->sensor[L->tension] > wk->threshold) damaged = 1;
        }
        if (ts <= cur && timer_fire(L, ch, w, t)) break;
        if (nb <= cur) {
            board_event(L, ch);
            nb += wk->period;
            w->boards += 1;
        }
    }
    w->cur = cur, w->nb = nb;
    wk->left = left;
    wk->damaged |= damaged;
}

static int get_long(PyObject *obj, PyObject *name, long *out) {
    PyObject *v = PyObject_GetAttr(obj, name);
    if (v == NULL) return -1;
    *out = PyLong_AsLong(v);
    Py_DECREF(v);
    return (*out == -1 && PyErr_Occurred()) ? -1 : 0;
}

/* A sweep's next_k: *on 0 for None. */
static int get_next(PyObject *sweep, int *on, long *next) {
    PyObject *v = PyObject_GetAttr(sweep, S_next_k);
    if (v == NULL) return -1;
    *on = v != Py_None;
    *next = *on ? PyLong_AsLong(v) : 0;
    Py_DECREF(v);
    return (*next == -1 && PyErr_Occurred()) ? -1 : 0;
}

static int set_next(PyObject *sweep, int on, long next) {
    if (!on) return PyObject_SetAttr(sweep, S_next_k, Py_None);
    PyObject *v = PyLong_FromLong(next);
    if (v == NULL) return -1;
    int rc = PyObject_SetAttr(sweep, S_next_k, v);
    Py_DECREF(v);
    return rc;
}

/* plan = (t0, dt, origin, period, codes per volt, spool address, spool low, spool gain,
 * kinds: bytes, codes: a buffer of int64 or None), twin.sweep_loop.SweepPlan. */
static int load_plan(Sweeps *w, PyObject *plan, Py_buffer *codes) {
    if (!PyTuple_Check(plan) || PyTuple_GET_SIZE(plan) != 10) {
        PyErr_SetString(PyExc_TypeError, "plan must be a tuple of ten (twin.sweep_loop)");
        return -1;
    }
    double *dv[] = {&w->t0, &w->dt, &w->origin, &w->period, &w->per_volt};
    for (int i = 0; i < 5; i++) {
        *dv[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(plan, i));
        if (*dv[i] == -1.0 && PyErr_Occurred()) return -1;
    }
    w->spool = PyNumber_AsSsize_t(PyTuple_GET_ITEM(plan, 5), PyExc_OverflowError);
    w->spool_lo = PyFloat_AsDouble(PyTuple_GET_ITEM(plan, 6));
    w->spool_gain = PyFloat_AsDouble(PyTuple_GET_ITEM(plan, 7));
    if (PyErr_Occurred()) return -1;
    PyObject *kinds = PyTuple_GET_ITEM(plan, 8), *cv = PyTuple_GET_ITEM(plan, 9);
    if (!PyBytes_Check(kinds)) {
        PyErr_SetString(PyExc_TypeError, "plan's kinds must be bytes");
        return -1;
    }
    w->kinds = (const unsigned char *)PyBytes_AS_STRING(kinds);
    w->nkinds = PyBytes_GET_SIZE(kinds);
    for (Py_ssize_t i = 0; i < w->nkinds; i++)
        if (w->kinds[i] > SRC_NONE) {
            PyErr_SetString(PyExc_ValueError, "plan's kinds must be 0..4");
            return -1;
        }
    if (cv == Py_None) return 0;
    if (PyObject_GetBuffer(cv, codes, PyBUF_SIMPLE)) return -1;
    w->codes = (const long long *)codes->buf;
    w->ncodes = codes->len / (Py_ssize_t)sizeof(long long);
    return 0;
}

/* The sweeps' state (None: no sweep), checked against the plan. */
static int load_sweeps(Sweeps *w, PyObject *ad, PyObject *da) {
    if (ad != Py_None) {
        PyObject *buf = PyObject_GetAttr(ad, S_buffer);
        if (buf == NULL) return -1;
        int is_list = PyList_Check(buf);
        w->ad_len = is_list ? (long)PyList_GET_SIZE(buf) : 0;
        Py_DECREF(buf);
        if (!is_list || get_next(ad, &w->ad_on, &w->ad_next) ||
            get_long(ad, S_interval, &w->ad_interval) || get_long(ad, S_n, &w->ad_n))
            return is_list ? -1 : (PyErr_SetString(PyExc_TypeError, "buffer: a list"), -1);
        if (w->ad_on && w->nkinds < 1) {
            PyErr_SetString(PyExc_ValueError, "an A/D sweep needs the plan's kinds");
            return -1;
        }
    }
    if (da != Py_None) {
        long channel, cyclic;
        if (get_next(da, &w->da_on, &w->da_next) || get_long(da, S_interval, &w->da_interval) ||
            get_long(da, S_index, &w->da_index) || get_long(da, S_channel, &channel) ||
            get_long(da, S_cyclic, &cyclic))
            return -1;
        w->da_channel = channel, w->da_cyclic = cyclic != 0;
        if (w->da_on && (w->codes == NULL || w->da_index < 0 || w->da_index >= w->ncodes ||
                         channel < 0 || channel > 1)) {
            PyErr_SetString(PyExc_ValueError, "the D/A sweep does not match the plan's codes");
            return -1;
        }
    }
    return 0;
}

/* The pass's A/D codes into the sweep's buffer, its next_k. */
static int store_ad(Sweeps *w, PyObject *ad) {
    if (ad == Py_None) return 0;
    PyObject *buf = PyObject_GetAttr(ad, S_buffer);
    if (buf == NULL) return -1;
    for (int i = 0; i < w->nheld; i++) {
        PyObject *v = PyLong_FromLong(w->held[i]);
        if (v == NULL || PyList_Append(buf, v)) {
            Py_XDECREF(v);
            Py_DECREF(buf);
            return -1;
        }
        Py_DECREF(v);
    }
    Py_DECREF(buf);
    w->nheld = 0;
    return set_next(ad, w->ad_on, w->ad_next);
}

/* The D/A sweep's position and the DAC it wrote (LabMaster.dac_codes, dac_volts). */
static int store_da(Sweeps *w, PyObject *da, PyObject *dac_codes, PyObject *dac_volts) {
    if (da == Py_None) return 0;
    PyObject *index = PyLong_FromLong(w->da_index);
    if (index == NULL) return -1;
    int rc = PyObject_SetAttr(da, S_index, index);
    Py_DECREF(index);
    if (rc || set_next(da, w->da_on, w->da_next)) return -1;
    if (!w->da_fired) return 0;
    PyObject *code = PyLong_FromLong(w->da_code), *volts = PyFloat_FromDouble(w->da_volts);
    rc = code == NULL || volts == NULL ||
         PySequence_SetItem(dac_codes, w->da_channel, code) ||
         PySequence_SetItem(dac_volts, w->da_channel, volts);
    Py_XDECREF(code);
    Py_XDECREF(volts);
    return rc ? -1 : 0;
}

/* Loop.sweep(n, stop, nb, period, ad, da, dac_codes, dac_volts, plan) -> (step, board's
 * next, python): twin.sweep_loop.CompiledSweeps.serve. */
static PyObject *Loop_sweep(Loop *L, PyObject *const *args, Py_ssize_t nargs) {
    Work wk;
    Channel ch[3];
    Sweeps w;
    Py_buffer codes = {0};
    PyObject *result = NULL;
    if (nargs != 9 || PyTuple_GET_SIZE(L->kept[K_CHANNELS]) != 3) {
        PyErr_SetString(PyExc_TypeError, "sweep(n, stop, nb, period, ad, da, dac_codes, "
                                         "dac_volts, plan) needs a loop with servo channels");
        return NULL;
    }
    memset(&w, 0, sizeof w);
    w.cur = PyLong_AsLong(args[0]), w.stop = PyLong_AsLong(args[1]);
    w.nb = PyLong_AsLong(args[2]), wk.period = PyLong_AsLong(args[3]);
    wk.sweeps = &w;
    w.da_read = args[7] == L->kept[K_DACS];
    if (PyErr_Occurred()) return NULL;
    if (wk.period < 1 || w.nb < w.cur) {
        PyErr_SetString(PyExc_ValueError, "need period >= 1 and the board's next step >= n");
        return NULL;
    }
    if (load_plan(&w, args[8], &codes) || load_sweeps(&w, args[4], args[5]) || load_arm(L, &wk))
        goto done;
    for (int j = 0; j < 3; j++)
        if (load_channel(L, j, &ch[j])) goto done;
    int full; /* a pass stopped with its hold of codes full: another pass follows */
    do {
        if (guarded(L, sweep_stretch, ch, &wk)) goto done;
        full = w.nheld == CODES_HELD;
        if (store_ad(&w, args[4])) goto done;
    } while (full && !w.python);
    if (store_da(&w, args[5], args[6], args[7]) || store_arm(L, &wk)) goto done;
    if (w.boards > 0)
        for (int j = 0; j < 3; j++)
            if (store_channel(L, j, &ch[j])) goto done;
    result = Py_BuildValue("llO", w.cur, w.nb, w.python ? Py_True : Py_False);
done:
    if (codes.obj != NULL) PyBuffer_Release(&codes);
    return result;
}

static PyObject *Loop_run(Loop *L, PyObject *const *args, Py_ssize_t nargs) {
    Work wk;
    Channel ch[3];
    if (PyTuple_GET_SIZE(L->kept[K_CHANNELS]) != 3) {
        PyErr_SetString(PyExc_TypeError, "this loop has no servo channels (an arm's own)");
        return NULL;
    }
    if (start_work(L, args, nargs, &wk)) return NULL;
    for (int j = 0; j < 3; j++)
        if (load_channel(L, j, &ch[j])) return NULL;
    if (guarded(L, stretch, ch, &wk)) return NULL;
    if (wk.count > 0)
        for (int j = 0; j < 3; j++)
            if (store_channel(L, j, &ch[j])) return NULL;
    if (store_arm(L, &wk)) return NULL;
    Py_RETURN_NONE;
}

static int Loop_traverse(Loop *L, visitproc visit, void *arg) {
    for (int i = 0; i < N_KEPT; i++) Py_VISIT(L->kept[i]);
    return 0;
}

static int Loop_clear(Loop *L) {
    for (int i = 0; i < N_KEPT; i++) Py_CLEAR(L->kept[i]);
    return 0;
}

static void Loop_dealloc(Loop *L) {
    PyObject_GC_UnTrack(L);
    Loop_clear(L);
    Py_TYPE(L)->tp_free((PyObject *)L);
}

static int read_index_table(PyObject *seq, Py_ssize_t n, Py_ssize_t *out) {
    if (!PySequence_Check(seq) || PySequence_Size(seq) != n) {
        PyErr_Format(PyExc_ValueError, "expected a sequence of %zd integers", n);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *v = PySequence_GetItem(seq, i);
        if (v == NULL) return -1;
        out[i] = PyNumber_AsSsize_t(v, PyExc_OverflowError);
        Py_DECREF(v);
        if (out[i] == -1 && PyErr_Occurred()) return -1;
    }
    return 0;
}

static int read_double_table(PyObject *seq, Py_ssize_t n, double *out) {
    if (!PySequence_Check(seq) || PySequence_Size(seq) != n) {
        PyErr_Format(PyExc_ValueError, "expected a sequence of %zd floats", n);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++)
        if (get_item(seq, i, &out[i])) return -1;
    return 0;
}

static void *as_pointer(PyObject *v) { return PyLong_AsVoidPtr(v); }

/* Loop(arm, model, data, channels, refs, dacs, fatal, pointers, indices, doubles):
 * pointers = (mjModel*, mjData*, mj_step, _mjPRIVATE_setTlsLogHandler,
 * _mjPRIVATE_getGlobalLogHandler, qpos, ctrl, sensordata, actuator_biasprm);
 * indices = qadr[3], cadr[3], tension, chunk, then (qadr, badr, cadr) of each static row;
 * doubles = mid[3], pot gain[3], lo[3], hi[3], then (base, centre, edge, inv_flank, rise,
 * ratio) of each static row. Built by twin.servo_loop.build_loop. */
static int Loop_init(Loop *L, PyObject *args, PyObject *kwds) {
    PyObject *arm, *model, *data, *channels, *refs, *dacs, *fatal, *ptrs, *ints, *dbls;
    if (!PyArg_ParseTuple(args, "OOOO!OOOOOO", &arm, &model, &data, &PyTuple_Type, &channels,
                          &refs, &dacs, &fatal, &ptrs, &ints, &dbls))
        return -1;
    Py_ssize_t nch = PyTuple_GET_SIZE(channels);
    if ((nch != 3 && nch != 0) || PyTuple_GET_SIZE(ptrs) != 9) {
        PyErr_SetString(PyExc_ValueError, "need three channels (or none) and nine pointers");
        return -1;
    }
    void *p[9];
    for (int i = 0; i < 9; i++) {
        p[i] = as_pointer(PyTuple_GET_ITEM(ptrs, i));
        if (PyErr_Occurred()) return -1;
    }
    Py_ssize_t iv[17];
    double dv[30];
    if (read_index_table(ints, 17, iv) || read_double_table(dbls, 30, dv)) return -1;
    L->m = p[0], L->d = p[1], L->step = (step_fn)p[2];
    L->set_tls = (set_tls_fn)p[3], L->get_global = (get_global_fn)p[4];
    L->qpos = p[5], L->ctrl = p[6], L->sensor = p[7], L->bias = p[8];
    for (int j = 0; j < 3; j++) {
        L->qadr[j] = iv[j], L->cadr[j] = iv[3 + j];
        L->mid[j] = dv[j], L->pot_gain[j] = dv[3 + j], L->lo[j] = dv[6 + j], L->hi[j] = dv[9 + j];
        StaticRow *w = &L->rows[j];
        w->qadr = iv[8 + 3 * j], w->badr = iv[9 + 3 * j], w->cadr = iv[10 + 3 * j];
        const double *r = &dv[12 + 6 * j];
        w->base = r[0], w->centre = r[1], w->edge = r[2];
        w->inv_flank = r[3], w->rise = r[4], w->ratio = r[5];
    }
    L->tension = iv[6];
    L->chunk = (long)iv[7];
    PyObject *kept[N_KEPT] = {arm, model, data, channels, refs, dacs, fatal};
    for (int i = 0; i < N_KEPT; i++) Py_XSETREF(L->kept[i], Py_NewRef(kept[i]));
    return 0;
}

static PyMethodDef Loop_methods[] = {
    {"run", (PyCFunction)(void (*)(void))Loop_run, METH_FASTCALL,
     "run(first, period, count): a stretch of board events, as Arm.servo_stepper's run."},
    {"sweep", (PyCFunction)(void (*)(void))Loop_sweep, METH_FASTCALL,
     "sweep(n, stop, nb, period, ad, da, dac_codes, plan): the board's and the Lab Master "
     "timer's events before stop (twin.sweep_loop)."},
    {"step", (PyCFunction)(void (*)(void))Loop_step, METH_FASTCALL,
     "step(n): n timesteps, as Arm.step."},
    {"set_drives", (PyCFunction)(void (*)(void))Loop_set_drives, METH_FASTCALL,
     "set_drives(body, shoulder, elbow): armature volts, as Arm.set_armature_voltages."},
    {"ramp", (PyCFunction)(void (*)(void))Loop_ramp, METH_FASTCALL,
     "ramp(i, sign, dv, count, move): Arm.ramp_until_moved's timestep, 0 for none."},
    {"record", (PyCFunction)(void (*)(void))Loop_record, METH_FASTCALL,
     "record(i, t, y, t0, time, dt, direction, bound, count): Arm.record_pot's last "
     "timestep and the clock after it."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject LoopType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "twin._servo_loop.Loop",
    .tp_basicsize = sizeof(Loop),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_doc = "The analog board's servo loop over an arm's mjModel/mjData, compiled.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Loop_init,
    .tp_dealloc = (destructor)Loop_dealloc,
    .tp_traverse = (traverseproc)Loop_traverse,
    .tp_clear = (inquiry)Loop_clear,
    .tp_methods = Loop_methods,
};

static int intern_names(void) {
    struct {
        PyObject **slot;
        const char *name;
    } names[] = {
        {&S_ident, "identification"}, {&S_id_gain, "identification_gain"},
        {&S_id_dac, "identification_dac"}, {&S_qp, "sat_pos_v"}, {&S_qn, "_qn"},
        {&S_gain, "gain"}, {&S_r, "_r"}, {&S_r1, "_r1"}, {&S_a, "_a"}, {&S_a1, "_a1"},
        {&S_x, "lag_state_v"}, {&S_e, "error_v"}, {&S_u, "amplified_v"},
        {&S_v, "armature_v"}, {&S_left, "_static_left"},
        {&S_threshold, "damage_threshold_n"}, {&S_damaged, "_damaged"},
        {&S_next_k, "next_k"}, {&S_interval, "interval"}, {&S_n, "n"}, {&S_buffer, "buffer"},
        {&S_index, "index"}, {&S_channel, "channel"}, {&S_cyclic, "cyclic"},
    };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        *names[i].slot = PyUnicode_InternFromString(names[i].name);
        if (*names[i].slot == NULL) return -1;
    }
    return 0;
}

static struct PyModuleDef servo_loop_module = {
    PyModuleDef_HEAD_INIT, "twin._servo_loop",
    "The analog board's servo loop and the arm's stepping, compiled (twin.servo_loop).", -1,
    NULL,
};

PyMODINIT_FUNC PyInit__servo_loop(void) {
    if (intern_names() || PyType_Ready(&LoopType) < 0) return NULL;
    PyObject *mod = PyModule_Create(&servo_loop_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddObjectRef(mod, "Loop", (PyObject *)&LoopType) < 0 ||
        PyModule_AddStringConstant(mod, "SOURCE_SHA256", SERVO_LOOP_SHA256) < 0 ||
        PyModule_AddIntConstant(mod, "LOG_ERROR", LOG_ERROR) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
