/* The grey-box's one-joint plant stepped in C (thesis §4.2 the DC joint, §4.7 the record).
 *
 * `rollout(constants, voltages, per, delay, out, profile)` steps the single-hinge model of
 * `twin.modelling.single_joint.JointPlant` - one hinge (total inertia, viscous damping)
 * driven by MuJoCo's `dcmotor` actuator with its current state and LuGre bristle state,
 * early activation, the implicitfast integrator - through a record: the armature voltage
 * per sample held `per` physics steps and set `delay` steps after the sample instant, the
 * angle read at every sample instant. With a static-friction profile (twin-side addition 3)
 * the static and Coulomb levels are set from the angle every `every` steps, as
 * `JointPlant._profile_chunk` does.
 *
 * Each step is `mj_step`'s arithmetic for this model written out (MuJoCo's
 * mj_fwdVelocity, mj_fwdActuation's dcmotor branches, mj_fwdAcceleration, mjd_smooth_vel,
 * mj_implicitSkip and mj_advance): the same double operations in the same order, built
 * with -O2 -ffp-contract=off (no fused multiply-adds), so the states are `mj_step`'s bit
 * for bit (tests/test_joint_plant.py compares them with ==). The constants are read by
 * `twin.joint_plant` from the compiled mjModel (and the mass matrix from its mjData), so
 * the model's numbers keep their one home in the MJCF built by MjSpec.
 *
 * Where `mj_step` would reset the simulation (a position, velocity or acceleration that is
 * not finite or beyond mjMAXVAL) the rollout stops and returns 1: the caller steps that
 * value set with MuJoCo itself.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#ifndef JOINT_PLANT_SHA256
#define JOINT_PLANT_SHA256 "unknown"
#endif

#define MINVAL 1e-15 /* mjMINVAL (include/mujoco/mjtype.h) */
#define MAXVAL 1e10  /* mjMAXVAL */

/* The model's constants, in the order twin.joint_plant.CONSTANTS names them. */
enum {
    C_TIMESTEP, C_MASS, C_DAMPING, C_GEAR, C_RESISTANCE, C_MOTORCONST, C_TE, C_SIGMA0,
    C_SIGMA1, C_COULOMB, C_STATIC, C_STRIBECK, C_TORQUE, N_CONSTANTS
};

/* The static-friction profile, in the order twin.joint_plant.PROFILE names them. */
enum { P_START, P_EVERY, P_CENTRE, P_HALF, P_FLANK, P_PEAK, P_BASE, N_PROFILE };

typedef struct {
    double q, v, z, i; /* angle, velocity, bristle, current */
} State;

typedef struct {
    double h, mass, damping, gear, r, k, te, s0, s1, fc, fs, vs, torque;
    double decay;     /* 1 - exp(-h/te): the current filter's exact step */
    double qh_invd;   /* 1 / (M - h qDeriv) */
    double invm;      /* 1 / M (mj_checkAcc's acceleration) */
    int bristle;      /* the LuGre bristle state is present (act[0]) */
} Plant;

static int bad(double x) { return x != x || x > MAXVAL || x < -MAXVAL; }

/* One `mj_step`; returns 1 where MuJoCo would reset the simulation. */
static int step(const Plant *p, State *s, double u) {
    if (bad(s->q) || bad(s->v)) return 1;
    double vel = p->gear * s->v;
    double passive = -s->v * p->damping;
    double a = 0.0, zdot = 0.0;
    if (p->bristle) {
        double ratio = vel / (p->vs > MINVAL ? p->vs : MINVAL);
        double g = p->fc + (p->fs - p->fc) * exp(-ratio * ratio);
        a = -p->s0 * fabs(vel) / (g > MINVAL ? g : MINVAL);
        zdot = a * s->z + vel;
    }
    double te = p->te > MINVAL ? p->te : MINVAL;
    double idot = (u / p->r - p->k / p->r * vel - s->i) / p->te;
    double inext = s->i + idot * te * p->decay;
    double force = p->k * inext;
    force += 0.0; /* the dcmotor bias: none with a current state (kept for a zero's sign) */
    if (p->bristle) force -= p->s0 * s->z + p->s1 * zdot;
    /* qfrc_smooth = qfrc_passive - qfrc_bias + qfrc_applied + qfrc_actuator; the bias is
     * zero for one hinge on its own axis without gravity */
    double smooth = ((passive - 0.0) + p->torque) + p->gear * force;
    if (bad(smooth * p->invm)) return 1; /* mj_checkAcc's acceleration */
    double qacc = (smooth + 0.0) * p->qh_invd; /* + qfrc_constraint, none */
    if (p->bristle) {
        double eah = exp(a * p->h);
        double ih = fabs(a) > MINVAL ? (eah - 1) / a : p->h;
        s->z = eah * s->z + ih * vel;
    }
    s->i = inext;
    s->v = s->v + qacc * p->h;
    s->q = s->q + p->h * s->v;
    return 0;
}

/* JointPlant._profile_chunk's level update: the static and Coulomb levels from the angle. */
static void set_levels(Plant *p, const double *prof, double fc0, double fs0, double q) {
    double reach = prof[P_HALF] + prof[P_FLANK];
    double angle = prof[P_START] + q;
    double factor = 1.0;
    if (fabs(prof[P_START] + q - prof[P_CENTRE]) < reach) {
        double x = (reach - fabs(angle - prof[P_CENTRE])) / prof[P_FLANK];
        x = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
        double base = prof[P_BASE];
        double level = base + (prof[P_PEAK] - base) * x * x * (3.0 - 2.0 * x);
        factor = level / base;
    }
    p->fc = fc0 * factor;
    p->fs = fs0 * factor;
}

/* A tuple of n floats into out; -1 with a TypeError naming `what` otherwise. */
static int floats_of(PyObject *tuple, int n, double *out, const char *what) {
    if (!PyTuple_Check(tuple) || PyTuple_GET_SIZE(tuple) != n) {
        PyErr_Format(PyExc_TypeError, "%s: a tuple of %d floats", what, n);
        return -1;
    }
    for (int j = 0; j < n; j++) {
        out[j] = PyFloat_AsDouble(PyTuple_GET_ITEM(tuple, j));
        if (out[j] == -1.0 && PyErr_Occurred()) return -1;
    }
    return 0;
}

static int plant_of(PyObject *tuple, Plant *p) {
    double c[N_CONSTANTS];
    if (floats_of(tuple, N_CONSTANTS, c, "constants") < 0) return -1;
    if (!(c[C_TE] > 0.0) || c[C_SIGMA0] < 0.0) {
        PyErr_SetString(PyExc_ValueError, "the plant needs a current state and sigma0 >= 0");
        return -1;
    }
    *p = (Plant){c[C_TIMESTEP], c[C_MASS], c[C_DAMPING], c[C_GEAR], c[C_RESISTANCE],
                 c[C_MOTORCONST], c[C_TE], c[C_SIGMA0], c[C_SIGMA1], c[C_COULOMB],
                 c[C_STATIC], c[C_STRIBECK], c[C_TORQUE], 0.0, 0.0, 0.0, c[C_SIGMA0] > 0.0};
    double te = p->te > MINVAL ? p->te : MINVAL;
    p->decay = 1 - exp(-p->h / te);
    /* mjd_smooth_vel: the dcmotor's d(force)/d(velocity), the LuGre micro-damping, the
     * joint's damping; mj_implicitSkip: qH = M - h qDeriv, factored */
    double bias_vel = 0.0;
    bias_vel += p->k * (0.0 - p->k) * (1 - exp(-p->h / p->te)) / (p->r > MINVAL ? p->r : MINVAL);
    if (p->s1 > 0) bias_vel -= p->s1;
    double qderiv = 0.0;
    if (bias_vel != 0) qderiv += p->gear * (p->gear * bias_vel);
    qderiv -= p->damping;
    p->qh_invd = 1 / (p->mass + qderiv * -p->h);
    p->invm = 1 / p->mass;
    return 0;
}

static int profile_of(PyObject *obj, double *prof) {
    if (obj == Py_None) return 0;
    if (floats_of(obj, N_PROFILE, prof, "profile (or None)") < 0) return -1;
    if (!(prof[P_EVERY] >= 1.0) || !(prof[P_FLANK] > 0.0) || !(prof[P_BASE] > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "profile: every >= 1, flank > 0, base > 0");
        return -1;
    }
    return 1;
}

/* The record stepped: angles (rad from 0) at the n sample instants into out. */
static int run(Plant *p, const double *volts, Py_ssize_t n, long per, long delay, double *out,
               const double *prof) {
    State s = {0.0, 0.0, 0.0, 0.0};
    double fc0 = p->fc, fs0 = p->fs;
    long every = prof ? (long)prof[P_EVERY] : 0;
    long steps = (long)n * per;
    out[0] = 0.0;
    for (long t = 0; t < steps; t++) {
        if (prof && t % every == 0) set_levels(p, prof, fc0, fs0, s.q);
        double u = t < delay ? 0.0 : volts[(t - delay) / per];
        if (step(p, &s, u)) return 1;
        if ((t + 1) % per == 0 && t + 1 < steps) out[(t + 1) / per] = s.q;
    }
    return 0;
}

static PyObject *rollout(PyObject *self, PyObject *args) {
    PyObject *constants, *profile_obj;
    Py_buffer volts, out;
    long per, delay;
    if (!PyArg_ParseTuple(args, "Oy*llw*O", &constants, &volts, &per, &delay, &out,
                          &profile_obj))
        return NULL;
    Plant p;
    double prof[N_PROFILE];
    int has_profile = -1, status = -1;
    Py_ssize_t n = volts.len / (Py_ssize_t)sizeof(double);
    if (plant_of(constants, &p) < 0 || (has_profile = profile_of(profile_obj, prof)) < 0) {
        goto done;
    }
    if (per < 1 || delay < 0 || n < 1 || out.len != volts.len) {
        PyErr_SetString(PyExc_ValueError, "per >= 1, delay >= 0, out as long as voltages");
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS;
    status = run(&p, (const double *)volts.buf, n, per, delay, (double *)out.buf,
                 has_profile ? prof : NULL);
    Py_END_ALLOW_THREADS;
done:
    PyBuffer_Release(&volts);
    PyBuffer_Release(&out);
    return status < 0 ? NULL : PyLong_FromLong(status);
}

static PyMethodDef methods[] = {
    {"rollout", rollout, METH_VARARGS,
     "rollout(constants, voltages, per, delay, out, profile) -> 0, or 1 where mj_step "
     "would reset: the one-joint plant through a record (twin.joint_plant)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef joint_plant_module = {
    PyModuleDef_HEAD_INIT, "twin._joint_plant",
    "The grey-box's one-joint plant stepped in C (twin.joint_plant).", -1, methods,
};

PyMODINIT_FUNC PyInit__joint_plant(void) {
    PyObject *mod = PyModule_Create(&joint_plant_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddStringConstant(mod, "SOURCE_SHA256", JOINT_PLANT_SHA256) < 0 ||
        PyModule_AddIntConstant(mod, "CONSTANTS", N_CONSTANTS) < 0 ||
        PyModule_AddIntConstant(mod, "PROFILE", N_PROFILE) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
