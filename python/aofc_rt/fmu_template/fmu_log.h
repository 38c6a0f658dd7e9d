/* The logging both wrappers share (fmu_common.h for one channel, fmu_channels.h for several):
   say, fail and CHECK_INSTANCE. A fragment, included by each after its instance_t is defined; not
   a header of its own. */

/* ---- logging */

static void say(instance_t *in, FMU_STATUS status, const char *category, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void say(instance_t *in, FMU_STATUS status, const char *category, const char *fmt, ...) {
    /* Errors always reach the logger; the rest only with debug logging on. */
    if (in == NULL || !FMU_HAS_LOGGER(in) || (status < FMU_ERROR && !in->logging)) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(in->msg, sizeof in->msg, fmt, ap);
    va_end(ap);
    /* Loggers may treat the message as a printf format: no '%' may reach them unescaped. */
    for (char *p = in->msg; *p != '\0'; ++p)
        if (*p == '%') *p = '?';
    FMU_LOG(in, status, category, in->msg);
}

static FMU_STATUS fail(instance_t *in, const char *fn, const char *why) {
    say(in, FMU_ERROR, "logStatusError", "%s: %s", fn, why);
    return FMU_ERROR;
}

#define CHECK_INSTANCE(c, fn) \
    if ((c) == NULL) return FMU_ERROR; \
    instance_t *in = (instance_t *)(c); \
    if (in->phase == PH_ERROR) return fail(in, fn, "the instance is in the error state (call " FMU_FN("Reset") ")")
