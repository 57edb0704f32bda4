/**
 * @file coverage.c
 * @brief coverage_cells(): the cell of the core's equal-area partition holding each direction.
 */
#include "binding.h"

#include "judge.h" /* trical_coverage_cell: the coverage figure draws the core's cells */

PyDoc_STRVAR(coverage_cells_doc,
             "coverage_cells(directions) -> bytes: the cell (0 .. COVERAGE_CELLS - 1) of the core's\n"
             "equal-area partition holding each row of directions, a C-contiguous (N, 3) buffer of doubles\n"
             "(unit vectors); one byte per row.");

static PyObject *py_coverage_cells(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return NULL;
    if (!binding_double_format(view.format) || view.ndim != 2 || view.shape[1] != 3) {
        PyBuffer_Release(&view);
        PyErr_SetString(PyExc_ValueError, "directions must be a C-contiguous (N, 3) buffer of doubles");
        return NULL;
    }
    const Py_ssize_t n = view.shape[0];
    PyObject *out = PyBytes_FromStringAndSize(NULL, n);
    if (out) {
        char *cells = PyBytes_AS_STRING(out);
        const char *u = view.buf;
        for (Py_ssize_t k = 0; k < n; k++) {
            double d[3]; /* copied: the view may be misaligned */
            memcpy(d, u + 3 * sizeof(double) * (size_t)k, sizeof d);
            cells[k] = (char)trical_coverage_cell(d);
        }
    }
    PyBuffer_Release(&view);
    return out;
}

PyMethodDef binding_coverage_methods[] = {
    {"coverage_cells", py_coverage_cells, METH_O, coverage_cells_doc},
    {NULL, NULL, 0, NULL},
};
