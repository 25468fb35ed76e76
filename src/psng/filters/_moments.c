/* Central moments mu2, mu3, mu4 of maps in one read of each map: the compiled kernel of
 * psng.filters.statistics.moments (which documents the method; psng.filters.statistics._moments_numpy is the
 * same computation in numpy, used where this module was not built).
 *
 * central_moments(x, out, centre_above): x is a 3-D buffer (maps, rows, columns) of float32
 * or float64 whose rows are contiguous (any row and map strides); out a writable contiguous
 * float64 buffer of maps x 3.  For each map the power sums sum y^p, p = 1..4, of y = x - shift
 * are accumulated in float64 about shift = 0; where mean^2 > centre_above x mean square they
 * are accumulated again about the mean; then the exact binomial conversion about the residual
 * mean.  Element j of a row goes to partial sum (lane) j mod LANES, and the lanes are added in
 * order: every addition happens in the same order on every machine and at any vector width
 * (the build disables floating-point contraction, so no fused multiply-add changes a rounding
 * either).  The GIL is released while summing.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

#define LANES 16

/* On x86-64 with GCC or clang, the sums are compiled for AVX-512, AVX2 and the baseline, and the
 * best one the CPU supports is chosen when the module loads (one build runs on any x86-64 node;
 * the roundings are the same in each, see above). */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && defined(__ELF__)
#define VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define VECTOR_CLONES
#endif

#define DEFINE_POWER_SUMS(NAME, T)                                                             \
    VECTOR_CLONES static void NAME(const char *map, Py_ssize_t rows, Py_ssize_t cols, Py_ssize_t row_stride, \
                     double shift, double sums[4])                                            \
    {                                                                                          \
        double a1[LANES] = {0}, a2[LANES] = {0}, a3[LANES] = {0}, a4[LANES] = {0};             \
        Py_ssize_t full = cols - cols % LANES;                                                 \
        for (Py_ssize_t r = 0; r < rows; r++) {                                                \
            const T *x = (const T *)(map + r * row_stride);                                    \
            for (Py_ssize_t i = 0; i < full; i += LANES) {                                     \
                for (int j = 0; j < LANES; j++) {                                              \
                    double y = (double)x[i + j] - shift;                                       \
                    double y2 = y * y;                                                         \
                    a1[j] += y;                                                                \
                    a2[j] += y2;                                                               \
                    a3[j] += y2 * y;                                                           \
                    a4[j] += y2 * y2;                                                          \
                }                                                                              \
            }                                                                                  \
            for (Py_ssize_t i = full; i < cols; i++) {                                         \
                double y = (double)x[i] - shift;                                               \
                double y2 = y * y;                                                             \
                a1[0] += y;                                                                    \
                a2[0] += y2;                                                                   \
                a3[0] += y2 * y;                                                               \
                a4[0] += y2 * y2;                                                              \
            }                                                                                  \
        }                                                                                      \
        sums[0] = sums[1] = sums[2] = sums[3] = 0.0;                                           \
        for (int j = 0; j < LANES; j++) {                                                      \
            sums[0] += a1[j];                                                                  \
            sums[1] += a2[j];                                                                  \
            sums[2] += a3[j];                                                                  \
            sums[3] += a4[j];                                                                  \
        }                                                                                      \
    }

DEFINE_POWER_SUMS(power_sums_f32, float)
DEFINE_POWER_SUMS(power_sums_f64, double)

typedef void (*power_sums_fn)(const char *, Py_ssize_t, Py_ssize_t, Py_ssize_t, double, double[4]);

/* The element type of a buffer format: 'f' or 'd' in native byte order, else 0. */
static char element_type(const char *format)
{
    if (format == NULL)
        return 'B';
    if (format[0] == '@' || format[0] == '=')
        format++;
#if PY_LITTLE_ENDIAN
    else if (format[0] == '<')
        format++;
#else
    else if (format[0] == '>' || format[0] == '!')
        format++;
#endif
    if ((format[0] == 'f' || format[0] == 'd') && format[1] == '\0')
        return format[0];
    return 0;
}

static PyObject *central_moments(PyObject *self, PyObject *args)
{
    PyObject *x_obj, *out_obj;
    double centre_above;
    if (!PyArg_ParseTuple(args, "OOd:central_moments", &x_obj, &out_obj, &centre_above))
        return NULL;
    Py_buffer x, out;
    if (PyObject_GetBuffer(x_obj, &x, PyBUF_STRIDES | PyBUF_FORMAT) < 0)
        return NULL;
    if (PyObject_GetBuffer(out_obj, &out, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(&x);
        return NULL;
    }
    PyObject *result = NULL;
    char type = element_type(x.format);
    if (x.ndim != 3) {
        PyErr_Format(PyExc_ValueError, "central_moments: maps must be 3-D (maps, rows, columns), got %d-D", x.ndim);
        goto done;
    }
    if (type == 0) {
        PyErr_Format(PyExc_TypeError, "central_moments: maps must be native float32 or float64, got format %s", x.format);
        goto done;
    }
    if (x.strides[2] != x.itemsize) {
        PyErr_SetString(PyExc_ValueError, "central_moments: the maps' rows must be contiguous");
        goto done;
    }
    Py_ssize_t n_maps = x.shape[0], rows = x.shape[1], cols = x.shape[2];
    if (element_type(out.format) != 'd' || out.len != n_maps * 3 * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "central_moments: out must be a contiguous float64 buffer of %zd x 3", n_maps);
        goto done;
    }
    if (rows * cols == 0) {
        PyErr_SetString(PyExc_ValueError, "central_moments: the maps have no pixels");
        goto done;
    }
    power_sums_fn sums_of = type == 'f' ? power_sums_f32 : power_sums_f64;
    double *m = (double *)out.buf;
    const double n = (double)(rows * cols);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n_maps; k++) {
        const char *map = (const char *)x.buf + k * x.strides[0];
        double s[4];
        sums_of(map, rows, cols, x.strides[1], 0.0, s);
        double mean = s[0] / n;
        if (mean * mean > centre_above * (s[1] / n)) {
            sums_of(map, rows, cols, x.strides[1], mean, s);
            mean = s[0] / n;
        }
        double e2 = s[1] / n, e3 = s[2] / n, e4 = s[3] / n;
        m[3 * k] = e2 - mean * mean;
        m[3 * k + 1] = e3 - 3.0 * mean * e2 + 2.0 * mean * mean * mean;
        m[3 * k + 2] = e4 - 4.0 * mean * e3 + 6.0 * mean * mean * e2 - 3.0 * mean * mean * mean * mean;
    }
    Py_END_ALLOW_THREADS
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&x);
    PyBuffer_Release(&out);
    return result;
}

static PyMethodDef methods[] = {
    {"central_moments", central_moments, METH_VARARGS,
     "central_moments(maps, out, centre_above): mu2, mu3, mu4 of each map of a 3-D float32 or "
     "float64 buffer into out (maps x 3, float64); see psng.filters.statistics.moments."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "psng.filters._moments", NULL, 0, methods};

PyMODINIT_FUNC PyInit__moments(void) { return PyModule_Create(&module); }
