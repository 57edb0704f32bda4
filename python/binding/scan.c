/**
 * @file scan.c
 * @brief scan_text(): the core's line scanner (include/trical_scan.h) over a bytes-like object.
 */
#include "binding.h"
#include "trical_scan.h"

PyDoc_STRVAR(scan_text_doc,
             "scan_text(data) -> (shapes, numbers)\n"
             "\n"
             "trical_scan_text() (trical_scan.h): one pass over the bytes of a text log (lines end at\n"
             "LF). shapes: every line's shape, the lines joined by b'\\n' as in data: a number -> b'0',\n"
             "a word -> b'a', a number with letters in it (12.5x) -> b'x', a run of blanks -> one b' ',\n"
             "other bytes kept. A token is a run of digits, dots and letters; a sign belongs to it when\n"
             "it leads a number (-5, +.5: not after a digit, dot or letter) or a word (+X, -Z: the\n"
             "token is a word) or is an exponent's (1e-5); an e/E between a mantissa and an\n"
             "exponent is the number's. numbers: data\n"
             "with every byte that is not part of a number (and every newline) made a space.");

static PyObject *py_scan_text(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_SIMPLE) < 0) return NULL;
    const size_t n = (size_t)view.len;
    /* The shapes are at most n bytes: scanned into memory of our own, then copied into a bytes
     * object of their length; the numbers are exactly n bytes, written in place. */
    char *shapes = PyMem_Malloc(n > 0 ? n : 1);
    PyObject *numbers = PyBytes_FromStringAndSize(NULL, view.len);
    if (!shapes || !numbers) {
        PyMem_Free(shapes);
        Py_XDECREF(numbers);
        PyBuffer_Release(&view);
        return PyErr_Occurred() ? NULL : PyErr_NoMemory();
    }
    char *num = PyBytes_AS_STRING(numbers);
    const char *text = view.buf;
    size_t len;
    Py_BEGIN_ALLOW_THREADS
    len = trical_scan_text(text, n, shapes, n, num);
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&view);
    PyObject *shapes_obj = PyBytes_FromStringAndSize(shapes, (Py_ssize_t)len);
    PyMem_Free(shapes);
    if (!shapes_obj) {
        Py_DECREF(numbers);
        return NULL;
    }
    return Py_BuildValue("(NN)", shapes_obj, numbers);
}

PyMethodDef binding_scan_methods[] = {
    {"scan_text", py_scan_text, METH_O, scan_text_doc},
    {NULL, NULL, 0, NULL},
};
