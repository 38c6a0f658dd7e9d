/* Test-only NumPy data-memory handler (NEP 49) that poisons freed array buffers.

   aofc_poison.install() makes it NumPy's handler for the current context: every array data buffer
   then comes straight from libc (malloc/calloc/realloc, so NumPy's small-buffer cache never hands a
   freed buffer back and ASan sees every free), and free fills the whole buffer with 0x41 before
   free(). A double read from a freed array then gives 2261634.5098039214 (0x4141414141414141)
   without ASan, and a heap-use-after-free report with it. realloc always moves (the old block is
   poisoned and freed), so stale pointers into a resized array are caught the same way.

   Without ASan, glibc's free() writes its free-list pointers over the first 16 bytes and a later
   malloc() soon hands the block out again, which would hide the poison: so the poisoned block first
   waits in a small FIFO quarantine (QUARANTINE_BLOCKS blocks, QUARANTINE_BYTES bytes) and is only
   then passed to free(). Under ASan (its runtime is in the process) free() is immediate: ASan has its
   own quarantine and must see the free to report the use after it.

   Built without sanitizer flags: the same .so loads in a plain interpreter and next to a preloaded
   ASan runtime (whose malloc, free, memset and malloc_usable_size it then calls). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#define NPY_NO_DEPRECATED_API NPY_1_22_API_VERSION
#include <numpy/arrayobject.h>

#include <dlfcn.h>
#include <malloc.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define AOFC_POISON_BYTE 0x41
#define QUARANTINE_BLOCKS 256
#define QUARANTINE_BYTES ((size_t)64 << 20)

static unsigned long long n_alloc, n_free; /* updated with __atomic builtins: frees may run without the GIL */

static void count(unsigned long long *c) { __atomic_fetch_add(c, 1ULL, __ATOMIC_RELAXED); }

static void *poison_malloc(void *ctx, size_t size) {
    (void)ctx;
    void *p = malloc(size);
    if (p) count(&n_alloc);
    return p;
}

static void *poison_calloc(void *ctx, size_t nelem, size_t elsize) {
    (void)ctx;
    void *p = calloc(nelem, elsize);
    if (p) count(&n_alloc);
    return p;
}

/* FIFO of poisoned blocks not yet passed to free(), oldest at q_head; only without ASan. */
static int use_quarantine; /* set once at import: no ASan runtime in the process */
static pthread_mutex_t q_lock = PTHREAD_MUTEX_INITIALIZER;
static void *q_ptr[QUARANTINE_BLOCKS];
static size_t q_size[QUARANTINE_BLOCKS];
static size_t q_head, q_count, q_bytes;

static void quarantine_or_free(void *ptr, size_t n) {
    if (!use_quarantine || n > QUARANTINE_BYTES / 4) {
        free(ptr);
        return;
    }
    pthread_mutex_lock(&q_lock);
    while (q_count == QUARANTINE_BLOCKS || (q_count && q_bytes + n > QUARANTINE_BYTES)) {
        free(q_ptr[q_head]);
        q_bytes -= q_size[q_head];
        q_head = (q_head + 1) % QUARANTINE_BLOCKS;
        --q_count;
    }
    const size_t tail = (q_head + q_count) % QUARANTINE_BLOCKS;
    q_ptr[tail] = ptr;
    q_size[tail] = n;
    q_bytes += n;
    ++q_count;
    pthread_mutex_unlock(&q_lock);
}

/* The whole usable block, not NumPy's size argument: never writes past the block, and with ASan
   malloc_usable_size is exactly the requested size. */
static void poison_free(void *ctx, void *ptr, size_t size) {
    (void)ctx;
    (void)size;
    if (!ptr) return;
    const size_t n = malloc_usable_size(ptr);
    memset(ptr, AOFC_POISON_BYTE, n);
    count(&n_free);
    quarantine_or_free(ptr, n);
}

static void *poison_realloc(void *ctx, void *ptr, size_t new_size) {
    if (!ptr) return poison_malloc(ctx, new_size);
    void *q = malloc(new_size ? new_size : 1);
    if (!q) return NULL; /* ptr stays valid, as with realloc */
    const size_t old = malloc_usable_size(ptr);
    memcpy(q, ptr, old < new_size ? old : new_size);
    count(&n_alloc);
    poison_free(ctx, ptr, old);
    return q;
}

/* Static: arrays keep a reference to the capsule, and the struct must outlive all of them. */
static PyDataMem_Handler poison_handler = {
    "aofc_poison", 1, {NULL, poison_malloc, poison_calloc, poison_realloc, poison_free}};

static PyObject *previous; /* the handler install() replaced first, for uninstall() */

static PyObject *install(PyObject *self, PyObject *noargs) {
    (void)self;
    (void)noargs;
    PyObject *capsule = PyCapsule_New(&poison_handler, "mem_handler", NULL);
    if (!capsule) return NULL;
    PyObject *old = PyDataMem_SetHandler(capsule);
    Py_DECREF(capsule);
    if (!old) return NULL;
    if (!previous)
        previous = old;
    else
        Py_DECREF(old);
    Py_RETURN_NONE;
}

static PyObject *uninstall(PyObject *self, PyObject *noargs) {
    (void)self;
    (void)noargs;
    PyObject *old = PyDataMem_SetHandler(previous); /* NULL: NumPy's default handler */
    if (!old) return NULL;
    Py_DECREF(old);
    Py_CLEAR(previous);
    Py_RETURN_NONE;
}

static PyObject *stats(PyObject *self, PyObject *noargs) {
    (void)self;
    (void)noargs;
    return Py_BuildValue("(KK)", __atomic_load_n(&n_alloc, __ATOMIC_RELAXED),
                         __atomic_load_n(&n_free, __ATOMIC_RELAXED));
}

static PyObject *quarantined(PyObject *self, PyObject *noargs) {
    (void)self;
    (void)noargs;
    return PyBool_FromLong(use_quarantine);
}

static PyMethodDef methods[] = {
    {"install", install, METH_NOARGS, "Make the poisoning handler NumPy's data allocator (this context)."},
    {"uninstall", uninstall, METH_NOARGS, "Restore the handler that install() replaced."},
    {"stats", stats, METH_NOARGS, "(allocations, poisoned frees) through the handler so far."},
    {"quarantined", quarantined, METH_NOARGS, "True if freed blocks wait in the quarantine (no ASan)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "aofc_poison",
                                    "Test-only NumPy allocator that poisons freed buffers with 0x41.",
                                    -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_aofc_poison(void) {
    import_array();
    use_quarantine = dlsym(RTLD_DEFAULT, "__asan_init") == NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    if (PyModule_AddStringConstant(m, "NAME", poison_handler.name) < 0 ||
        PyModule_AddIntConstant(m, "BYTE", AOFC_POISON_BYTE) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
