/*
 * Status codes of the roadform C core.
 *
 * Every core function returns one of these; 0 is success.  The Python
 * binding (roadform_module.c) is the only place that turns them into
 * exceptions, so the core stays free of Python.h and can be tested alone.
 */
#ifndef RF_STATUS_H
#define RF_STATUS_H

typedef enum {
    RF_OK = 0,
    RF_ERR_NOMEM = 1,          /* an allocation failed */
    RF_ERR_BAD_INPUT = 2,      /* an argument is outside its domain */
    RF_ERR_STEP_UNDERFLOW = 3, /* step size fell below 10 ulp of t */
    RF_ERR_MAX_STEPS = 4,      /* step-count limit reached */
    RF_ERR_NONFINITE = 5,      /* state or derivative became inf/NaN */
    RF_ERR_LOAD_RANGE = 6,     /* load evaluated outside its sample range */
    RF_ERR_RHS = 7,            /* the right-hand side reported a failure */
    RF_ERR_NOT_COVERED = 8,    /* a point lies where no cut of an envelope reaches */
    RF_ERR_INTERRUPTED = 9     /* the interrupt poll asked a long loop to stop */
} rf_status;

/* Optional poll for long loops (Ctrl-C): the loop calls poll(ctx) every so
 * often and returns RF_ERR_INTERRUPTED when it answers nonzero.  The binding's
 * poll takes the GIL for a moment to run Python's signal handlers. */
typedef struct {
    int (*poll)(void *ctx);
    void *ctx;
} rf_interrupt;

static inline int rf_interrupted(const rf_interrupt *it)
{
    return it && it->poll && it->poll(it->ctx);
}

/* Static, human-readable text for a status code (never NULL). */
const char *rf_status_message(int status);

#endif /* RF_STATUS_H */
