/*
 * The fmi2CallbackLogger that cosim hands to every FMU instance.
 *
 * The FMI 2.0 logger is C-variadic: FMUs pass a printf format and its arguments.
 * Stable Rust can call variadic functions but cannot define one, so this file does
 * the one thing Rust cannot: it formats the message with vsnprintf and forwards the
 * finished text to Rust.
 *
 * The component environment that cosim passes to fmi2Instantiate points to a Rust
 * `LogSink` whose first field is the forwarding function, so this file needs no
 * global state and no link-time reference to a Rust symbol.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*cosim_forward_fn)(void *env, const char *instance_name, int status,
                                 const char *category, const char *message);

/* The prefix of the Rust `LogSink` (#[repr(C)]) that this file may read. */
struct cosim_log_sink {
    cosim_forward_fn forward;
};

void cosim_logger(void *env, const char *instance_name, int status,
                  const char *category, const char *message, ...)
{
    char small[1024];
    char *text = small;
    char *large = NULL;
    va_list args;
    int needed;

    if (message == NULL) {
        message = "";
    }

    va_start(args, message);
    needed = vsnprintf(small, sizeof small, message, args);
    va_end(args);

    if (needed < 0) {
        /* A broken format: show it as written rather than nothing. */
        text = (char *)message;
    } else if ((size_t)needed >= sizeof small) {
        /* Long messages (e.g. a dump of a solver state) get a buffer of their own. */
        large = malloc((size_t)needed + 1);
        if (large != NULL) {
            va_start(args, message);
            vsnprintf(large, (size_t)needed + 1, message, args);
            va_end(args);
            text = large;
        }
        /* Without memory the truncated first 1023 bytes are still worth reporting. */
    }

    if (env != NULL) {
        ((struct cosim_log_sink *)env)->forward(env, instance_name, status, category, text);
    } else {
        /* The standard says the FMU passes back the environment it was given; some
         * FMUs pass NULL anyway. There is no instance to file the message under, so
         * it goes to stderr rather than being lost. */
        fprintf(stderr, "[%s] %s: %s\n", instance_name ? instance_name : "?",
                category ? category : "", text);
    }

    free(large);
}
