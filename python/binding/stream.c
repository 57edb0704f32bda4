/**
 * @file stream.c
 * @brief The stream calibrator (trical_stream_*) in a writable buffer the Python StreamCalibrator owns.
 */
#include "binding.h"

/* ------------------------------------------------------------ the stream calibrator */

/* The stream in a writable buffer (a bytearray the Python StreamCalibrator owns). */
static trical_stream *stream_of(Py_buffer *view) {
    if (view->readonly || view->len < 0) {
        PyErr_SetString(PyExc_ValueError, "the stream's memory must be a writable buffer");
        return NULL;
    }
    return (trical_stream *)view->buf;
}

PyDoc_STRVAR(stream_init_doc, "stream_init(memory) -> int: trical_stream_init() in the writable buffer memory;\n"
                              "returns the capacity in readings.");

static PyObject *py_stream_init(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_WRITABLE) < 0) return NULL;
    trical_stream *s = NULL;
    trical_status st = trical_stream_init(view.buf, (size_t)view.len, &s);
    PyBuffer_Release(&view);
    if (st != TRICAL_OK) {
        PyErr_Format(PyExc_ValueError, "cannot lay a stream out in %zd bytes: %s", view.len, trical_status_str(st));
        return NULL;
    }
    return PyLong_FromSize_t(trical_stream_capacity((size_t)view.len));
}

PyDoc_STRVAR(stream_add_doc, "stream_add(memory, readings) -> None: trical_stream_add() for each row of readings,\n"
                             "a C-contiguous (N, 3) buffer of doubles; ValueError at the first non-finite row.");

static PyObject *py_stream_add(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *mem_obj, *readings_obj;
    if (!PyArg_ParseTuple(args, "OO:stream_add", &mem_obj, &readings_obj)) return NULL;
    Py_buffer mem, view;
    if (PyObject_GetBuffer(mem_obj, &mem, PyBUF_WRITABLE) < 0) return NULL;
    if (PyObject_GetBuffer(readings_obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(&mem);
        return NULL;
    }
    trical_stream *s = stream_of(&mem);
    Py_ssize_t bad = -1;
    if (s && (!binding_double_format(view.format) || view.ndim != 2 || view.shape[1] != 3)) {
        PyErr_SetString(PyExc_ValueError, "readings must be a C-contiguous (N, 3) buffer of doubles");
        s = NULL;
    }
    if (s) {
        const char *y = view.buf;
        for (Py_ssize_t k = 0; k < view.shape[0] && bad < 0; k++) {
            double d[3]; /* copied: the view may be misaligned */
            memcpy(d, y + 3 * sizeof(double) * (size_t)k, sizeof d);
            if (trical_stream_add(s, d) != TRICAL_OK) bad = k;
        }
    }
    PyBuffer_Release(&view);
    PyBuffer_Release(&mem);
    if (!s) return NULL;
    if (bad >= 0) return PyErr_Format(PyExc_ValueError, "reading %zd (0-based) is NaN or infinite", bad);
    Py_RETURN_NONE;
}

PyDoc_STRVAR(stream_state_doc, "stream_state(memory) -> dict: count, seen, coverage_fraction, coverage_gap_deg,\n"
                               "coverage_gap_direction, and 'readings' (bytes: count rows of 3 doubles).");

static PyObject *py_stream_state(PyObject *self, PyObject *arg) {
    binding_state *st = binding_state_of(self);
    Py_buffer mem;
    if (PyObject_GetBuffer(arg, &mem, PyBUF_WRITABLE) < 0) return NULL;
    trical_stream *s = stream_of(&mem);
    PyObject *d = s ? PyDict_New() : NULL;
    if (d) {
        trical_real fraction, gap, dir[3];
        trical_stream_coverage(s, &fraction, &gap, dir);
        const size_t count = trical_stream_count(s);
        if (PUT(d, count, PyLong_FromSize_t(count)) < 0 || PUT(d, seen, PyLong_FromSize_t(trical_stream_seen(s))) < 0 ||
            PUT(d, coverage_fraction, PyFloat_FromDouble(fraction)) < 0 ||
            PUT(d, coverage_gap_deg, PyFloat_FromDouble(gap)) < 0 ||
            PUT(d, coverage_gap_direction, binding_tuple_of_reals(dir, 3)) < 0 ||
            PUT(d, readings, PyBytes_FromStringAndSize((const char *)trical_stream_readings(s),
                                                         (Py_ssize_t)(3 * count * sizeof(double)))) < 0)
            Py_CLEAR(d);
    }
    PyBuffer_Release(&mem);
    return d;
}

/* The fields of a result the settle rule reads, from a dict of the result's keys (as calibrate()
 * gives them): -1 with an exception when one is missing or of the wrong type. */
static int settle_fields(PyObject *d, trical_result *r) {
    memset(r, 0, sizeof *r);
    PyObject *m = PyDict_Check(d) ? PyDict_GetItemString(d, "matrix") : NULL;
    PyObject *sm = PyDict_Check(d) ? PyDict_GetItemString(d, "uncertainty_matrix") : NULL;
    PyObject *o = PyDict_Check(d) ? PyDict_GetItemString(d, "offset") : NULL;
    PyObject *so = PyDict_Check(d) ? PyDict_GetItemString(d, "uncertainty_offset") : NULL;
    PyObject *v = PyDict_Check(d) ? PyDict_GetItemString(d, "verdict") : NULL;
    PyObject *mo = PyDict_Check(d) ? PyDict_GetItemString(d, "model") : NULL;
    PyObject *c = PyDict_Check(d) ? PyDict_GetItemString(d, "canonical") : NULL;
    PyObject *g = PyDict_Check(d) ? PyDict_GetItemString(d, "coverage_gap_deg") : NULL;
    if (!m || !sm || !o || !so || !v || !mo || !c || !g) {
        PyErr_SetString(PyExc_TypeError, "stream_settled: a result dict with matrix, uncertainty_matrix, offset, "
                                         "uncertainty_offset, verdict, model, canonical, coverage_gap_deg");
        return -1;
    }
    for (int i = 0; i < 3; i++) {
        PyObject *row = PySequence_GetItem(m, i), *srow = PySequence_GetItem(sm, i);
        PyObject *oi = PySequence_GetItem(o, i), *soi = PySequence_GetItem(so, i);
        int bad = !row || !srow || !oi || !soi;
        if (!bad) {
            r->offset[i] = (trical_real)PyFloat_AsDouble(oi);
            r->uncertainty.offset[i] = (trical_real)PyFloat_AsDouble(soi);
            for (int j = 0; j < 3 && !bad; j++) {
                PyObject *x = PySequence_GetItem(row, j), *sx = PySequence_GetItem(srow, j);
                bad = !x || !sx;
                if (!bad) {
                    r->matrix[i][j] = (trical_real)PyFloat_AsDouble(x);
                    r->uncertainty.matrix[i][j] = (trical_real)PyFloat_AsDouble(sx);
                }
                Py_XDECREF(x);
                Py_XDECREF(sx);
            }
        }
        Py_XDECREF(row);
        Py_XDECREF(srow);
        Py_XDECREF(oi);
        Py_XDECREF(soi);
        if (bad || PyErr_Occurred()) return -1;
    }
    r->verdict = (trical_verdict)PyLong_AsLong(v);
    r->model = (trical_model)PyLong_AsLong(mo);
    r->report.canonical = (trical_canonical)PyLong_AsLong(c);
    r->coverage.gap_deg = (trical_real)PyFloat_AsDouble(g);
    return PyErr_Occurred() ? -1 : 0;
}

PyDoc_STRVAR(stream_settled_doc,
             "stream_settled(earlier, later, coverage_gap_deg, tolerance) -> bool: trical_stream_settled() of two\n"
             "results, each a dict of matrix, uncertainty_matrix, offset, uncertainty_offset (rows of floats),\n"
             "verdict, model, canonical (their C codes) and coverage_gap_deg.");

static PyObject *py_stream_settled(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *a_obj, *b_obj;
    double gap, tolerance;
    if (!PyArg_ParseTuple(args, "OOdd:stream_settled", &a_obj, &b_obj, &gap, &tolerance)) return NULL;
    trical_result a, b;
    if (settle_fields(a_obj, &a) < 0 || settle_fields(b_obj, &b) < 0) return NULL;
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    st.judgment.coverage_gap_deg = (trical_real)gap;
    return PyBool_FromLong(trical_stream_settled(&a, &b, &st, (trical_real)tolerance));
}

PyDoc_STRVAR(stream_bytes_doc, "stream_bytes(capacity) -> int: trical_stream_bytes(capacity).");

static PyObject *py_stream_bytes(PyObject *self, PyObject *arg) {
    (void)self;
    Py_ssize_t n = PyLong_AsSsize_t(arg);
    if (n == -1 && PyErr_Occurred()) return NULL;
    if (n < 0) {
        PyErr_SetString(PyExc_ValueError, "capacity must be >= 0");
        return NULL;
    }
    return PyLong_FromSize_t(trical_stream_bytes((size_t)n));
}

PyMethodDef binding_stream_methods[] = {
    {"stream_init", py_stream_init, METH_O, stream_init_doc},
    {"stream_add", py_stream_add, METH_VARARGS, stream_add_doc},
    {"stream_state", py_stream_state, METH_O, stream_state_doc},
    {"stream_bytes", py_stream_bytes, METH_O, stream_bytes_doc},
    {"stream_settled", py_stream_settled, METH_VARARGS, stream_settled_doc},
    {NULL, NULL, 0, NULL},
};
