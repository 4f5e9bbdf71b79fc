/*
 * roadform._core: the CPython/NumPy binding of the C core.
 *
 * This is the only file that includes Python.h.  Each entry point converts
 * its inputs exactly once (PyArray_FROM_OTF to C-contiguous float64),
 * releases the GIL around the pure-C work, and cleans up through one fail:
 * label.  Status codes become exceptions in raise_status() only.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <string.h>

#include "rf_dopri5.h"
#include "rf_status.h"
#include "rf_swing.h"

/* Exception classes from roadform.errors, looked up once at import. */
static PyObject *InputError, *IntegrationError, *StepSizeError, *StepLimitError,
    *NonFiniteError;

/* ---- status codes -> exceptions (the one place) ---- */

/* Raise the exception for status; t is the time reached (NaN if none).
 * Always returns NULL so callers can `return raise_status(...)`. */
static PyObject *raise_status(int status, const char *where, double t)
{
    PyObject *cls = IntegrationError;
    switch (status) {
    case RF_ERR_NOMEM:
        return PyErr_NoMemory();
    case RF_ERR_BAD_INPUT:
        PyErr_Format(InputError, "%s: %s", where, rf_status_message(status));
        return NULL;
    case RF_ERR_STEP_UNDERFLOW:
        cls = StepSizeError;
        break;
    case RF_ERR_MAX_STEPS:
        cls = StepLimitError;
        break;
    case RF_ERR_NONFINITE:
        cls = NonFiniteError;
        break;
    default:
        break;
    }
    PyObject *msg;
    if (isnan(t)) {
        msg = PyUnicode_FromFormat("%s: %s", where, rf_status_message(status));
    } else {
        char *t_text = PyOS_double_to_string(t, 'r', 0, 0, NULL);
        if (!t_text)
            return NULL;
        msg = PyUnicode_FromFormat("%s: %s (integration reached t = %s s)", where,
                                   rf_status_message(status), t_text);
        PyMem_Free(t_text);
    }
    if (!msg)
        return NULL;
    PyObject *exc = PyObject_CallFunction(cls, "Od", msg, t);
    Py_DECREF(msg);
    if (exc) {
        PyErr_SetObject(cls, exc);
        Py_DECREF(exc);
    }
    return NULL;
}

/* ---- input conversion helpers ---- */

/* obj -> new reference to a C-contiguous float64 array with ndim 1 (or NULL
 * with an exception naming the argument). Py_None gives NULL without error
 * when allow_none. */
static PyArrayObject *as_vector(PyObject *obj, const char *name, int allow_none, int *failed)
{
    *failed = 0;
    if (obj == NULL || obj == Py_None) {
        if (!allow_none) {
            PyErr_Format(InputError, "%s is required", name);
            *failed = 1;
        }
        return NULL;
    }
    PyArrayObject *arr =
        (PyArrayObject *)PyArray_FROM_OTF(obj, NPY_DOUBLE, NPY_ARRAY_IN_ARRAY);
    if (!arr) {
        *failed = 1;
        return NULL;
    }
    if (PyArray_NDIM(arr) != 1) {
        PyErr_Format(InputError, "%s must be 1-D, got %d dimensions", name, PyArray_NDIM(arr));
        Py_DECREF(arr);
        *failed = 1;
        return NULL;
    }
    return arr;
}

static const double *data_of(PyArrayObject *a) { return a ? (const double *)PyArray_DATA(a) : NULL; }
static size_t size_of(PyArrayObject *a) { return a ? (size_t)PyArray_SIZE(a) : 0; }

/* Arrays backing an rf_load; released by load_args_clear. */
typedef struct {
    PyArrayObject *amplitude, *omega, *phase, *sample_t, *sample_m;
} load_args;

static void load_args_clear(load_args *a)
{
    Py_CLEAR(a->amplitude);
    Py_CLEAR(a->omega);
    Py_CLEAR(a->phase);
    Py_CLEAR(a->sample_t);
    Py_CLEAR(a->sample_m);
}

/* Build an rf_load from the keyword values; 0 on success, -1 with an exception. */
static int load_from_args(rf_load *load, load_args *a, double constant, PyObject *amplitude,
                          PyObject *omega, PyObject *phase, PyObject *sample_t,
                          PyObject *sample_m)
{
    int failed;
    memset(load, 0, sizeof *load);
    if (sample_t != NULL && sample_t != Py_None) {
        a->sample_t = as_vector(sample_t, "sample_t", 0, &failed);
        if (failed)
            return -1;
        a->sample_m = as_vector(sample_m, "sample_m", 0, &failed);
        if (failed)
            return -1;
        if (size_of(a->sample_t) != size_of(a->sample_m) || size_of(a->sample_t) < 2) {
            PyErr_Format(InputError,
                         "sample_t and sample_m must have the same length >= 2, got %zu and %zu",
                         size_of(a->sample_t), size_of(a->sample_m));
            return -1;
        }
        load->kind = RF_LOAD_SAMPLED;
        load->n_samples = size_of(a->sample_t);
        load->sample_t = data_of(a->sample_t);
        load->sample_m = data_of(a->sample_m);
    } else {
        a->amplitude = as_vector(amplitude, "amplitude", 1, &failed);
        if (failed)
            return -1;
        a->omega = as_vector(omega, "omega", 1, &failed);
        if (failed)
            return -1;
        a->phase = as_vector(phase, "phase", 1, &failed);
        if (failed)
            return -1;
        size_t nh = size_of(a->amplitude);
        if (size_of(a->omega) != nh || size_of(a->phase) != nh) {
            PyErr_Format(InputError,
                         "amplitude, omega and phase must have equal lengths, got %zu, %zu, %zu",
                         nh, size_of(a->omega), size_of(a->phase));
            return -1;
        }
        load->kind = RF_LOAD_HARMONIC;
        load->constant = constant;
        load->n_harmonics = nh;
        load->amplitude = data_of(a->amplitude);
        load->omega = data_of(a->omega);
        load->phase = data_of(a->phase);
    }
    if (rf_load_check(load) != RF_OK) {
        PyErr_SetString(InputError,
                        "load data must be finite and sample times strictly increasing");
        return -1;
    }
    return 0;
}

/* ---- entry points ---- */

PyDoc_STRVAR(solve_swing_doc,
             "solve_swing(inertia, damping, stiffness, y0, t0, t1, *, t_eval=None, rtol=1e-3,\n"
             "            atol=1e-6, max_step=inf, first_step=0.0, max_steps=10**7,\n"
             "            constant=0.0, amplitude=None, omega=None, phase=None,\n"
             "            sample_t=None, sample_m=None)\n"
             "--\n\n"
             "Integrate J*th'' + c*th' + k*th = M(t) by Dormand-Prince 5(4) (SI units).\n\n"
             "M(t) is harmonic (constant + sum amplitude*sin(omega*t + phase)) or, when\n"
             "sample_t is given, linear between samples (sample_t, sample_m).\n"
             "first_step=0 selects the first step automatically.  Returns\n"
             "(t, y, nfev, naccept, nreject) with y of shape (len(t), 2): at t_eval if\n"
             "given, else at every accepted step.  Low level: use roadform.simulate_swing.");

static PyObject *py_solve_swing(PyObject *self, PyObject *args, PyObject *kwds)
{
    (void)self;
    static char *kwlist[] = {"inertia",  "damping",    "stiffness", "y0",        "t0",
                             "t1",       "t_eval",     "rtol",      "atol",      "max_step",
                             "first_step", "max_steps", "constant", "amplitude", "omega",
                             "phase",    "sample_t",   "sample_m",  NULL};
    double inertia, damping, stiffness, t0, t1;
    PyObject *y0_obj, *t_eval_obj = Py_None, *atol_obj = NULL;
    PyObject *amp_obj = Py_None, *omega_obj = Py_None, *phase_obj = Py_None;
    PyObject *st_obj = Py_None, *sm_obj = Py_None;
    double constant = 0.0;
    rf_dopri5_options opts = rf_dopri5_default_options();

    if (!PyArg_ParseTupleAndKeywords(args, kwds, "dddOdd|$OdOddldOOOOO", kwlist, &inertia,
                                     &damping, &stiffness, &y0_obj, &t0, &t1, &t_eval_obj,
                                     &opts.rtol, &atol_obj, &opts.max_step, &opts.first_step,
                                     &opts.max_steps, &constant, &amp_obj, &omega_obj,
                                     &phase_obj, &st_obj, &sm_obj))
        return NULL;

    PyArrayObject *y0 = NULL, *t_eval = NULL, *atol = NULL, *y_out = NULL, *t_out = NULL;
    load_args la = {0};
    rf_trajectory traj = {0};
    PyObject *result = NULL;
    int failed, status;
    rf_swing_model model;
    rf_dopri5_stats stats = {0};

    y0 = as_vector(y0_obj, "y0", 0, &failed);
    if (failed)
        goto fail;
    if (size_of(y0) != 2) {
        PyErr_Format(InputError, "y0 must have 2 elements (theta, theta_dot), got %zu",
                     size_of(y0));
        goto fail;
    }
    if (atol_obj && atol_obj != Py_None) {
        if (PyFloat_Check(atol_obj) || PyLong_Check(atol_obj)) {
            opts.atol = PyFloat_AsDouble(atol_obj);
            if (opts.atol == -1.0 && PyErr_Occurred())
                goto fail;
        } else {
            atol = as_vector(atol_obj, "atol", 0, &failed);
            if (failed)
                goto fail;
            if (size_of(atol) != 2) {
                PyErr_Format(InputError, "atol must be a scalar or have 2 elements, got %zu",
                             size_of(atol));
                goto fail;
            }
            opts.atol_vec = data_of(atol);
        }
    }
    t_eval = as_vector(t_eval_obj, "t_eval", 1, &failed);
    if (failed)
        goto fail;
    if (load_from_args(&model.load, &la, constant, amp_obj, omega_obj, phase_obj, st_obj,
                       sm_obj) < 0)
        goto fail;
    model.inertia = inertia;
    model.damping = damping;
    model.stiffness = stiffness;

    if (t_eval) {
        npy_intp dims[2] = {PyArray_DIM(t_eval, 0), 2};
        y_out = (PyArrayObject *)PyArray_SimpleNew(2, dims, NPY_DOUBLE);
        if (!y_out)
            goto fail;
        t_out = (PyArrayObject *)PyArray_NewCopy(t_eval, NPY_CORDER);
        if (!t_out)
            goto fail;
    }

    Py_BEGIN_ALLOW_THREADS;
    status = rf_swing_solve(&model, data_of(y0), t0, t1, &opts, data_of(t_eval),
                            size_of(t_eval), y_out ? (double *)PyArray_DATA(y_out) : NULL,
                            t_eval ? NULL : &traj, &stats);
    Py_END_ALLOW_THREADS;
    if (status != RF_OK) {
        raise_status(status, "solve_swing", stats.t);
        goto fail;
    }

    if (!t_eval) {
        npy_intp nt = (npy_intp)traj.length, dims[2] = {nt, 2};
        t_out = (PyArrayObject *)PyArray_SimpleNew(1, &nt, NPY_DOUBLE);
        y_out = (PyArrayObject *)PyArray_SimpleNew(2, dims, NPY_DOUBLE);
        if (!t_out || !y_out)
            goto fail;
        memcpy(PyArray_DATA(t_out), traj.t, sizeof(double) * traj.length);
        memcpy(PyArray_DATA(y_out), traj.y, sizeof(double) * 2 * traj.length);
    }
    result = Py_BuildValue("OOlll", t_out, y_out, stats.nfev, stats.naccept, stats.nreject);

fail:
    rf_trajectory_free(&traj);
    load_args_clear(&la);
    Py_XDECREF(y0);
    Py_XDECREF(atol);
    Py_XDECREF(t_eval);
    Py_XDECREF(t_out);
    Py_XDECREF(y_out);
    return result;
}

PyDoc_STRVAR(load_moment_doc,
             "load_moment(t, *, constant=0.0, amplitude=None, omega=None, phase=None,\n"
             "            sample_t=None, sample_m=None)\n"
             "--\n\n"
             "Moment M(t) (N m) of a harmonic or sampled load at the times t (1-D, s).");

static PyObject *py_load_moment(PyObject *self, PyObject *args, PyObject *kwds)
{
    (void)self;
    static char *kwlist[] = {"t", "constant", "amplitude", "omega", "phase",
                             "sample_t", "sample_m", NULL};
    PyObject *t_obj, *amp_obj = Py_None, *omega_obj = Py_None, *phase_obj = Py_None;
    PyObject *st_obj = Py_None, *sm_obj = Py_None;
    double constant = 0.0;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O|$dOOOOO", kwlist, &t_obj, &constant,
                                     &amp_obj, &omega_obj, &phase_obj, &st_obj, &sm_obj))
        return NULL;

    PyArrayObject *t = NULL, *m = NULL;
    load_args la = {0};
    rf_load load;
    int failed, status;

    t = as_vector(t_obj, "t", 0, &failed);
    if (failed)
        goto fail;
    if (load_from_args(&load, &la, constant, amp_obj, omega_obj, phase_obj, st_obj, sm_obj) < 0)
        goto fail;
    m = (PyArrayObject *)PyArray_SimpleNew(1, PyArray_DIMS(t), NPY_DOUBLE);
    if (!m)
        goto fail;
    Py_BEGIN_ALLOW_THREADS;
    status = rf_load_moment_many(&load, size_of(t), data_of(t), (double *)PyArray_DATA(m));
    Py_END_ALLOW_THREADS;
    if (status != RF_OK) {
        raise_status(status, "load_moment", NAN);
        goto fail;
    }
    Py_DECREF(t);
    load_args_clear(&la);
    return (PyObject *)m;

fail:
    load_args_clear(&la);
    Py_XDECREF(t);
    Py_XDECREF(m);
    return NULL;
}

/* A new float64 array copied from a C array of the given shape. */
static PyObject *array_from(const double *data, int ndim, npy_intp *dims)
{
    PyObject *a = PyArray_SimpleNew(ndim, dims, NPY_DOUBLE);
    if (a)
        memcpy(PyArray_DATA((PyArrayObject *)a), data,
               sizeof(double) * (size_t)PyArray_SIZE((PyArrayObject *)a));
    return a;
}

PyDoc_STRVAR(dopri5_tableau_doc,
             "dopri5_tableau()\n--\n\n"
             "The C core's Dormand-Prince tableau as a dict of arrays: A (7, 6; the last\n"
             "row is the FSAL stage), B (6,), C (7,), E (7,) = b5 - b4, P (7, 4).");

static PyObject *py_dopri5_tableau(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    npy_intp dA[2] = {7, 6}, dB[1] = {6}, dC[1] = {7}, dP[2] = {7, 4};
    PyObject *A = array_from(&rf_dopri5_A[0][0], 2, dA);
    PyObject *B = array_from(rf_dopri5_B, 1, dB);
    PyObject *C = array_from(rf_dopri5_C, 1, dC);
    PyObject *E = array_from(rf_dopri5_E, 1, dC);
    PyObject *P = array_from(&rf_dopri5_P[0][0], 2, dP);
    PyObject *result = NULL;
    if (A && B && C && E && P)
        result = Py_BuildValue("{sOsOsOsOsO}", "A", A, "B", B, "C", C, "E", E, "P", P);
    Py_XDECREF(A);
    Py_XDECREF(B);
    Py_XDECREF(C);
    Py_XDECREF(E);
    Py_XDECREF(P);
    return result;
}

static PyMethodDef core_methods[] = {
    {"solve_swing", (PyCFunction)(void (*)(void))py_solve_swing, METH_VARARGS | METH_KEYWORDS,
     solve_swing_doc},
    {"load_moment", (PyCFunction)(void (*)(void))py_load_moment, METH_VARARGS | METH_KEYWORDS,
     load_moment_doc},
    {"dopri5_tableau", py_dopri5_tableau, METH_NOARGS, dopri5_tableau_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef core_module = {
    PyModuleDef_HEAD_INIT, "roadform._core",
    "C core of roadform (Dormand-Prince 5(4) boom-swing solver and load models).", -1,
    core_methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__core(void)
{
    import_array();

    PyObject *errors = PyImport_ImportModule("roadform.errors");
    if (!errors)
        return NULL;
    InputError = PyObject_GetAttrString(errors, "InputError");
    IntegrationError = PyObject_GetAttrString(errors, "IntegrationError");
    StepSizeError = PyObject_GetAttrString(errors, "StepSizeError");
    StepLimitError = PyObject_GetAttrString(errors, "StepLimitError");
    NonFiniteError = PyObject_GetAttrString(errors, "NonFiniteError");
    Py_DECREF(errors);
    if (!InputError || !IntegrationError || !StepSizeError || !StepLimitError ||
        !NonFiniteError)
        return NULL;
    return PyModule_Create(&core_module);
}
