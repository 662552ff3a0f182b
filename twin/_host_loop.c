/* The door's hot routines compiled, with the host loops that poll them (thesis §7.1 and
 * App. B/D: TIMRR, POSITN, ADIN, ESC; §7.2d GO's inner loop; App. B GCLOSE and GOPEN).
 *
 * A `Door` (built by `twin.host_loop.build_door` from a `twin.host.Host`) runs a host
 * loop in C: `stream` is GO's `stream_segment` (TIMRR, Horner's rule over six terms, NINT,
 * POSITN, ESC every so many ms), `close_poll` and `open_poll` are the ADIN polls of
 * GCLOSE and GOPEN. Each routine does what the Python door does, on the same values in
 * the same order (built with -O2 -ffp-contract=off, no -ffast-math): TIMRR is
 * `floor((t - start) * 1000 + 1e-9)`, a cost is added to the host clock as
 * `Twin.advance` adds it, NINT is `floor(a + 0.5)` or `-floor(0.5 - a)`.
 *
 * The twin stays the one writer of its clock. The loop keeps a copy of the host clock and
 * of `Twin.wake_time`: an advance that ends before the wake time would only move the
 * clock, so the copy moves; any other advance, and every call into Python, first hands
 * the clock over (`Twin.advance_from(t, cost)`, which validates it and serves what is
 * due) and the command sets sent since (`PPI8255.load_joint_dacs(b, s, e, sets)`: only
 * the last set's registers can be seen, the board counts every load). Before a lent
 * board event (Twin.lease) only the three DAC volts the board reads are written, as the
 * short path writes them (`DAC_VOLTS[code]` into `InterfaceBoard.dac_volts`). While the loop
 * runs, nothing else runs, so nothing can see the registers or change a source in
 * between: a conversion (ADIN) is made once per hand-over, and POSITN's short path
 * (`PPI8255.joint_dacs_ready`) is asked once. What the C does not model (a code out of
 * range, a timer not started, ESC) is the Python routine itself, called after a
 * hand-over. tests/test_host_loop.py holds the whole to the Python loops with ==.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#ifndef HOST_LOOP_SHA256
#define HOST_LOOP_SHA256 "unknown"
#endif

/* The Python objects a Door calls, by index in Door.kept. */
enum {
    K_HOST,    /* the twin.host.Host (its costs are read at each hand-over) */
    K_TIMERS,  /* LabMaster.timer_starts, timer -> start (s) */
    K_ADVANCE, /* Twin.advance_from */
    K_LEASE,   /* Twin.lease */
    K_RETURN,  /* Twin.return_lease */
    K_SERVE,   /* ServoBoard.serve_stretch (Twin.lent_stepping) */
    K_STEP,    /* Arm.step (Twin.lent_stepping) */
    K_TIMRR,   /* Host.timrr */
    K_POSITN,  /* Host.positn */
    K_ESC,     /* Host.esc */
    K_ADC,     /* LabMaster.adc */
    K_READY,   /* PPI8255.joint_dacs_ready */
    K_LOAD,    /* PPI8255.load_joint_dacs */
    K_VOLTS,   /* InterfaceBoard.dac_volts, the live list the board's servo reads */
    K_TABLE,   /* interface_board.DAC_VOLTS, a code's volts */
    N_KEPT
};
/* The costs, as the Python objects Host's routines hand to Twin.advance. */
enum { C_CALL, C_POSITN, C_ADC, N_COSTS };

typedef struct {
    PyObject_HEAD
    PyObject *kept[N_KEPT];
    PyObject *cost_obj[N_COSTS];
    double cost[N_COSTS];
    double t, wake;   /* the host clock and the twin's wake time */
    long n, free, nb, k; /* the physics step, the lease's end, the board's next event, period */
    double t0, dt;    /* the twin's start (s) and timestep (s) */
    double timer0;    /* timer 0's start (s), if have_timer */
    int have_timer;
    int ready;        /* POSITN's short path: 1 yes, 0 no, -1 not asked since the hand-over */
    int code_ok;      /* `code` is the conversion of `code_channel` since the hand-over */
    long code, code_channel;
    long pending;     /* command sets sent on the short path, not yet handed over */
    long pb, ps, pe;  /* the last of them (12-bit codes) */
} Door;

static PyObject *S_costs, *S_call_s, *S_latch_write_s, *S_adc_s, *ZERO, *THREE, *CHANNEL0;

static double as_double(PyObject *v) {
    double x = PyFloat_AsDouble(v);
    if (x == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        return NAN; /* not a number: the Python routine raises on the object itself */
    }
    return x;
}

/* After Python ran: the costs, timer 0 and what the short paths know, read again. */
static int refresh(Door *D) {
    PyObject *costs = PyObject_GetAttr(D->kept[K_HOST], S_costs);
    if (costs == NULL) return -1;
    PyObject *call = PyObject_GetAttr(costs, S_call_s);
    PyObject *latch = call ? PyObject_GetAttr(costs, S_latch_write_s) : NULL;
    PyObject *adc = latch ? PyObject_GetAttr(costs, S_adc_s) : NULL;
    Py_DECREF(costs);
    PyObject *positn = adc ? PyNumber_Multiply(THREE, latch) : NULL; /* 3 * latch_write_s */
    Py_XDECREF(latch);
    if (positn == NULL) {
        Py_XDECREF(call), Py_XDECREF(adc);
        return -1;
    }
    PyObject *objs[N_COSTS] = {call, positn, adc};
    for (int i = 0; i < N_COSTS; i++) {
        Py_XSETREF(D->cost_obj[i], objs[i]);
        D->cost[i] = as_double(objs[i]);
    }
    PyObject *start = PyDict_GetItemWithError(D->kept[K_TIMERS], CHANNEL0);
    if (start == NULL && PyErr_Occurred()) return -1;
    D->have_timer = start != NULL && PyFloat_CheckExact(start);
    D->timer0 = D->have_timer ? PyFloat_AS_DOUBLE(start) : 0.0;
    D->ready = -1;
    D->code_ok = 0;
    return 0;
}

/* Twin.lease(): (time, wake_time, n, free, board next, board period, t0, dt). */
static int set_clock(Door *D, PyObject *lease) {
    if (lease == NULL) return -1;
    if (!PyTuple_Check(lease) || PyTuple_GET_SIZE(lease) != 8) {
        Py_DECREF(lease);
        PyErr_SetString(PyExc_TypeError, "Twin.lease must give eight numbers");
        return -1;
    }
    PyObject **v = &PyTuple_GET_ITEM(lease, 0);
    D->t = PyFloat_AsDouble(v[0]), D->wake = PyFloat_AsDouble(v[1]);
    D->n = PyLong_AsLong(v[2]), D->free = PyLong_AsLong(v[3]);
    D->nb = PyLong_AsLong(v[4]), D->k = PyLong_AsLong(v[5]);
    D->t0 = PyFloat_AsDouble(v[6]), D->dt = PyFloat_AsDouble(v[7]);
    Py_DECREF(lease);
    return PyErr_Occurred() ? -1 : refresh(D);
}

/* The command sets sent since the last hand-over, handed to the PPI (the last one's codes). */
static int flush(Door *D) {
    if (D->pending == 0) return 0;
    PyObject *r = PyObject_CallFunction(D->kept[K_LOAD], "llll", D->pb, D->ps, D->pe, D->pending);
    D->pending = 0;
    if (r == NULL) return -1;
    Py_DECREF(r);
    return 0;
}

/* Hand the clock and the loads over, with the advance `cost` (0 for none). */
static int hand_over(Door *D, PyObject *cost) {
    if (flush(D)) return -1;
    PyObject *t = PyFloat_FromDouble(D->t);
    if (t == NULL) return -1;
    PyObject *n = t ? PyLong_FromLong(D->n) : NULL;
    PyObject *r = n ? PyObject_CallFunctionObjArgs(D->kept[K_ADVANCE], t, cost, n, NULL) : NULL;
    Py_XDECREF(t), Py_XDECREF(n);
    return set_clock(D, r);
}

/* A lent stretch stopped by an error: the loads and the clock back to the twin as
 * Twin.advance leaves them when a step raises; the error stays the one raised. */
static int give_back(Door *D) {
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    if (flush(D) == 0) {
        PyObject *r = PyObject_CallFunction(D->kept[K_RETURN], "dld", D->t, D->n, D->wake);
        Py_XDECREF(r);
    }
    PyErr_Clear();
    PyErr_Restore(type, value, tb);
    return -1;
}

/* The three DAC volts of the last command set sent, as the short path's load writes them
 * (the rest of the loads at the hand-over): what the board's events read. */
static void write_dacs(Door *D) {
    long codes[3] = {D->pb, D->ps, D->pe};
    for (int j = 0; j < 3; j++)
        PyList_SetItem(D->kept[K_VOLTS], j, Py_NewRef(PyTuple_GET_ITEM(D->kept[K_TABLE], codes[j])));
}

/* Twin.advance's board-only stretch to step `target` (Twin.lease): the board's events
 * through it, then the steps left, with the calls Twin.advance makes. */
static int serve_lent(Door *D, long target) {
    if (D->nb <= target) {
        if (D->pending) write_dacs(D);
        PyObject *r = PyObject_CallFunction(D->kept[K_SERVE], "ll", D->n, target + 1);
        if (r == NULL) return give_back(D);
        long last = PyLong_AsLong(r);
        Py_DECREF(r);
        if (last == -1 && PyErr_Occurred()) return give_back(D);
        D->n = last, D->nb = last + D->k;
    }
    if (D->n < target) {
        PyObject *r = PyObject_CallFunction(D->kept[K_STEP], "l", target - D->n);
        if (r == NULL) return give_back(D);
        Py_DECREF(r);
        D->n = target;
    }
    D->wake = D->t0 + ((double)(D->n + 1) - 2e-6) * D->dt;
    D->code_ok = 0; /* the physics moved */
    return 0;
}

/* Twin.advance(cost) of routine cost `i`: the copy moves while it stays before the wake;
 * past it, the lent stretch, or the hand-over when another source is due. */
static int advance(Door *D, int i) {
    double s = D->cost[i], t = D->t + s;
    if (!(s >= 0.0 && s < HUGE_VAL)) return hand_over(D, D->cost_obj[i]);
    if (t < D->wake) {
        D->t = t;
        return 0;
    }
    long target = (long)((t - D->t0) / D->dt + 1e-6);
    if (target <= D->n) { /* no step crossed after all: the clock alone, the wake kept */
        D->t = t;
        return 0;
    }
    if (target >= D->free || D->nb <= D->n) return hand_over(D, D->cost_obj[i]);
    D->t = t;
    return serve_lent(D, target);
}

/* A Python routine `fn(arg)` (`fn()` for NULL) of the door, after a hand-over; its result,
 * the clock read back. */
static PyObject *call_routine(Door *D, PyObject *fn, PyObject *arg) {
    if (hand_over(D, ZERO)) return NULL;
    PyObject *r = arg ? PyObject_CallOneArg(fn, arg) : PyObject_CallNoArgs(fn);
    if (r == NULL) return NULL;
    if (set_clock(D, PyObject_CallNoArgs(D->kept[K_LEASE]))) {
        Py_DECREF(r);
        return NULL;
    }
    return r;
}

/* TIMRR(0) as Host.timrr: the ms since TIMST as a whole number, then the call's cost. */
static int timrr(Door *D, double *ms) {
    if (!D->have_timer) { /* not started: the Python routine says so */
        PyObject *r = call_routine(D, D->kept[K_TIMRR], CHANNEL0);
        if (r == NULL) return -1;
        *ms = PyFloat_AsDouble(r);
        Py_DECREF(r);
        return PyErr_Occurred() ? -1 : 0;
    }
    *ms = floor((D->t - D->timer0) * 1000.0 + 1e-9) * 1.0;
    return advance(D, C_CALL);
}

/* NINT of one value as the Python int the Python loop makes (raising as math.floor). */
static PyObject *nint_object(double a) {
    if (a >= 0) return PyLong_FromDouble(floor(a + 0.5));
    PyObject *x = PyLong_FromDouble(floor(0.5 - a));
    if (x == NULL) return NULL;
    PyObject *neg = PyNumber_Negative(x);
    Py_DECREF(x);
    return neg;
}

/* POSITN of NINT(a[0..2]): the short path, or the Python routine with the Python ints. */
static int positn(Door *D, const double a[3]) {
    double r[3];
    int in_range = 1;
    for (int j = 0; j < 3; j++) {
        r[j] = a[j] >= 0 ? floor(a[j] + 0.5) : -floor(0.5 - a[j]);
        in_range = in_range && r[j] >= -2048.0 && r[j] <= 2047.0; /* NaN: not */
    }
    if (in_range && D->ready < 0) {
        PyObject *ok = PyObject_CallNoArgs(D->kept[K_READY]);
        if (ok == NULL) return -1;
        D->ready = PyObject_IsTrue(ok);
        Py_DECREF(ok);
        if (D->ready < 0) return -1;
    }
    if (in_range && D->ready) {
        D->pb = (long)r[0] & 0xFFF, D->ps = (long)r[1] & 0xFFF, D->pe = (long)r[2] & 0xFFF;
        D->pending++;
        return advance(D, C_POSITN);
    }
    if (hand_over(D, ZERO)) return -1; /* the clock the Python loop's error would leave */
    PyObject *codes = PyList_New(3);
    if (codes == NULL) return -1;
    for (int j = 0; j < 3; j++) {
        PyObject *c = nint_object(a[j]);
        if (c == NULL) {
            Py_DECREF(codes);
            return -1;
        }
        PyList_SET_ITEM(codes, j, c);
    }
    PyObject *res = call_routine(D, D->kept[K_POSITN], codes);
    Py_DECREF(codes);
    Py_XDECREF(res);
    return res == NULL ? -1 : 0;
}

/* ESC as Host.esc (the Python routine): 1 pressed, 0 not, -1 error. */
static int esc(Door *D) {
    PyObject *r = call_routine(D, D->kept[K_ESC], NULL);
    if (r == NULL) return -1;
    int pressed = PyObject_IsTrue(r);
    Py_DECREF(r);
    return pressed;
}

static inline double horner(const double *c, double t) {
    return ((((c[0] * t + c[1]) * t + c[2]) * t + c[3]) * t + c[4]) * t + c[5];
}

/* stream(coefficients, tout_ms, esc_every_ms) -> (n, stopped): GO's stream_segment. */
static PyObject *Door_stream(Door *D, PyObject *const *args, Py_ssize_t nargs) {
    double c[18], tout, every;
    if (nargs != 3 || !PyTuple_Check(args[0]) || PyTuple_GET_SIZE(args[0]) != 18) {
        PyErr_SetString(PyExc_TypeError, "stream(18 coefficients, tout_ms, esc_every_ms)");
        return NULL;
    }
    for (int i = 0; i < 18; i++) c[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(args[0], i));
    tout = PyFloat_AsDouble(args[1]);
    every = PyFloat_AsDouble(args[2]);
    if (PyErr_Occurred() || set_clock(D, PyObject_CallNoArgs(D->kept[K_LEASE]))) return NULL;
    long n = 0;
    double next_esc = every;
    for (;;) {
        double t, a[3];
        if (timrr(D, &t)) goto fail;
        if (t > tout) t = tout;
        a[0] = horner(c, t), a[1] = horner(c + 6, t), a[2] = horner(c + 12, t);
        if (positn(D, a)) goto fail;
        n++;
        if (t >= tout) break;
        if (t >= next_esc) {
            next_esc += every;
            int pressed = esc(D);
            if (pressed < 0) goto fail;
            if (pressed) return Py_BuildValue("lO", n, Py_True);
        }
    }
    if (hand_over(D, ZERO)) return NULL;
    return Py_BuildValue("lO", n, Py_False);
fail:
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_SystemError, "host loop failed");
    return NULL;
}

/* ADIN(channel) as Host.adin: the conversion (once per hand-over), then its cost. */
static int adin(Door *D, long channel, long *code) {
    if (!D->code_ok || D->code_channel != channel) {
        if (hand_over(D, ZERO)) return -1;
        PyObject *ch = PyLong_FromLong(channel);
        PyObject *r = ch ? PyObject_CallOneArg(D->kept[K_ADC], ch) : NULL;
        Py_XDECREF(ch);
        if (r == NULL) return -1;
        D->code = PyLong_AsLong(r);
        Py_DECREF(r);
        if (D->code == -1 && PyErr_Occurred()) return -1;
        D->code_ok = 1, D->code_channel = channel;
    }
    *code = D->code;
    return advance(D, C_ADC);
}

static int parse_poll(PyObject *const *args, Py_ssize_t nargs, Py_ssize_t want, double *v) {
    if (nargs != want) {
        PyErr_Format(PyExc_TypeError, "expected %zd arguments", want);
        return -1;
    }
    for (Py_ssize_t i = 0; i < want; i++) v[i] = PyFloat_AsDouble(args[i]);
    return PyErr_Occurred() ? -1 : 0;
}

/* close_poll(channel, t0, timeout_s) -> timed_out: GCLOSE's `while ADIN > 0` wait. */
static PyObject *Door_close_poll(Door *D, PyObject *const *args, Py_ssize_t nargs) {
    double v[3];
    long code;
    if (parse_poll(args, nargs, 3, v) || set_clock(D, PyObject_CallNoArgs(D->kept[K_LEASE])))
        return NULL;
    int timed_out = 0;
    for (;;) {
        if (adin(D, (long)v[0], &code)) return NULL;
        if (code <= 0) break;
        if (D->t - v[1] > v[2]) {
            timed_out = 1;
            break;
        }
    }
    if (hand_over(D, ZERO)) return NULL;
    return PyBool_FromLong(timed_out);
}

/* open_poll(channel, t0, pot_code, timeout_s, stall_s) -> (timed_out, code): GOPEN's
 * wait from its first ADIN on (the rise and the stall as gripper_open_to's). */
static PyObject *Door_open_poll(Door *D, PyObject *const *args, Py_ssize_t nargs) {
    double v[5];
    long best, code;
    if (parse_poll(args, nargs, 5, v) || set_clock(D, PyObject_CallNoArgs(D->kept[K_LEASE])))
        return NULL;
    long channel = (long)v[0], target = (long)v[2];
    if (adin(D, channel, &best)) return NULL;
    double t_rise = D->t;
    int timed_out = 0;
    code = best;
    while (code < target) {
        if (D->t - v[1] > v[3]) {
            timed_out = 1;
            break;
        }
        if (adin(D, channel, &code)) return NULL;
        if (code > best)
            best = code, t_rise = D->t;
        else if (D->t - t_rise > v[4])
            break;
    }
    if (hand_over(D, ZERO)) return NULL;
    return Py_BuildValue("Ol", timed_out ? Py_True : Py_False, code);
}

static int Door_traverse(Door *D, visitproc visit, void *arg) {
    for (int i = 0; i < N_KEPT; i++) Py_VISIT(D->kept[i]);
    for (int i = 0; i < N_COSTS; i++) Py_VISIT(D->cost_obj[i]);
    return 0;
}

static int Door_clear(Door *D) {
    for (int i = 0; i < N_KEPT; i++) Py_CLEAR(D->kept[i]);
    for (int i = 0; i < N_COSTS; i++) Py_CLEAR(D->cost_obj[i]);
    return 0;
}

static void Door_dealloc(Door *D) {
    PyObject_GC_UnTrack(D);
    Door_clear(D);
    Py_TYPE(D)->tp_free((PyObject *)D);
}

/* Door(host, timer_starts, advance_from, lease, return_lease, serve, step, timrr, positn,
 * esc, adc, ready, load, dac_volts, DAC_VOLTS): built by twin.host_loop.build_door. */
static int Door_init(Door *D, PyObject *args, PyObject *kwds) {
    PyObject *k[N_KEPT];
    if (!PyArg_ParseTuple(args, "OO!OOOOOOOOOOOO!O!", &k[0], &PyDict_Type, &k[1], &k[2], &k[3],
                          &k[4], &k[5], &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], &k[12],
                          &PyList_Type, &k[13], &PyTuple_Type, &k[14]))
        return -1;
    if (PyList_GET_SIZE(k[13]) != 3 || PyTuple_GET_SIZE(k[14]) != 4096) {
        PyErr_SetString(PyExc_ValueError, "need the three DAC volts and the 4096 codes' volts");
        return -1;
    }
    for (int i = 0; i < N_KEPT; i++) Py_XSETREF(D->kept[i], Py_NewRef(k[i]));
    D->pending = 0;
    return 0;
}

static PyMethodDef Door_methods[] = {
    {"stream", (PyCFunction)(void (*)(void))Door_stream, METH_FASTCALL,
     "stream(coefficients, tout_ms, esc_every_ms) -> (n, stopped): GO's stream_segment."},
    {"close_poll", (PyCFunction)(void (*)(void))Door_close_poll, METH_FASTCALL,
     "close_poll(channel, t0, timeout_s) -> timed_out: GCLOSE's wait."},
    {"open_poll", (PyCFunction)(void (*)(void))Door_open_poll, METH_FASTCALL,
     "open_poll(channel, t0, pot_code, timeout_s, stall_s) -> (timed_out, code): GOPEN's."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject DoorType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "twin._host_loop.Door",
    .tp_basicsize = sizeof(Door),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_doc = "The door's hot routines and the host loops that poll them, compiled.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Door_init,
    .tp_dealloc = (destructor)Door_dealloc,
    .tp_traverse = (traverseproc)Door_traverse,
    .tp_clear = (inquiry)Door_clear,
    .tp_methods = Door_methods,
};

static struct PyModuleDef host_loop_module = {
    PyModuleDef_HEAD_INIT, "twin._host_loop",
    "The door's hot routines and the host loops that poll them, compiled (twin.host_loop).", -1,
    NULL,
};

PyMODINIT_FUNC PyInit__host_loop(void) {
    S_costs = PyUnicode_InternFromString("costs");
    S_call_s = PyUnicode_InternFromString("call_s");
    S_latch_write_s = PyUnicode_InternFromString("latch_write_s");
    S_adc_s = PyUnicode_InternFromString("adc_s");
    ZERO = PyFloat_FromDouble(0.0);
    THREE = PyLong_FromLong(3);
    CHANNEL0 = PyLong_FromLong(0);
    if (!S_costs || !S_call_s || !S_latch_write_s || !S_adc_s || !ZERO || !THREE || !CHANNEL0 ||
        PyType_Ready(&DoorType) < 0)
        return NULL;
    PyObject *mod = PyModule_Create(&host_loop_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddObjectRef(mod, "Door", (PyObject *)&DoorType) < 0 ||
        PyModule_AddStringConstant(mod, "SOURCE_SHA256", HOST_LOOP_SHA256) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
