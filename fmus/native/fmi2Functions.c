/* FMI 2.0 co-simulation interface of a native UCI component FMU, shared by every kind (the kinds are
 * modules under uci_component.h, as Reference-FMUs' models share one fmi2Functions.c).
 *
 * Variables and value references follow fmus/variables.py (the model description is written from the same
 * table; uci_variables.h, generated from it, lays them out): frequency, frequency_echo, time_is_frequency,
 * status_message, n_interfaces, n_loads, load_case, frequency_min, frequency_max, the tunable parameters,
 * D_re, D_im, T_re, T_im, u_re, u_im, F_re, F_im, then per interface its name, reference point and axes,
 * then the load-case names, then (a bushing) the Boolean rubber_variants (uci_set_variants: per-line spectra
 * for many rubbers on the same lines). Outputs are computed lazily
 * when read and cached on the frequency; with time_is_frequency the communication time is the frequency. A
 * refused parameter value is logged, reported in status_message and not taken (fmi2Warning); a line that
 * cannot be computed (outside a table or the validated rubber range) gives NaN outputs and a message.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "uci_component.h"
#include "uci_variables.h"

typedef struct {
    UciResource res;
    UciComponent c;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char *name;
    int n, nt, nvr;
    UciLayout L;  /* the value references (uci_variables.h) */
    int vr_V;     /* rubber_variants (bushings), else -1 */
    double *real; /* every Real variable by value reference (others unused) */
    int load_case, time_is_frequency, initialized, warned_range;
    double start_time, key;
    int dirty;
    cplx *D, *T;
    char status[UCI_MSG];
} Instance;

enum { VR_FREQ = UCI_VR_FREQUENCY, VR_ECHO = UCI_VR_FREQUENCY_ECHO, VR_TIME = UCI_VR_TIME_IS_FREQUENCY,
       VR_STATUS = UCI_VR_STATUS_MESSAGE, VR_NIF = UCI_VR_N_INTERFACES, VR_NLOADS = UCI_VR_N_LOADS,
       VR_LOAD = UCI_VR_LOAD_CASE, VR_FMIN = UCI_VR_FREQUENCY_MIN, VR_FMAX = UCI_VR_FREQUENCY_MAX };
static const char *const HEAD_NAMES[UCI_HEAD] = UCI_HEAD_NAMES;

static char *copy(const char *t) {
    char *out = (char *)malloc(strlen(t) + 1);
    if (out) strcpy(out, t);
    return out;
}

static void logf_(Instance *s, fmi2Status status, const char *category, const char *fmt, ...) {
    if (!s->logger) return;
    char buf[UCI_MSG + 64];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    s->logger(s->env, s->name ? s->name : "uci", status, category, "%s", buf);
}

static void report(Instance *s, const char *msg) {
    size_t k = strlen(msg); /* kept whole up to the status buffer, cut there (a bounded message) */
    if (k >= sizeof s->status) k = sizeof s->status - 1;
    memcpy(s->status, msg, k);
    s->status[k] = 0;
    if (msg[0]) logf_(s, fmi2Error, "logStatusError", "%s", msg);
}

static void update(Instance *s) {
    double f = s->real[VR_FREQ];
    int n = s->n;
    if (s->dirty || f != s->key) {
        char msg[UCI_MSG];
        if (uci_line(&s->c, f, s->D, s->T, msg)) {
            for (int i = 0; i < n * n; i++) s->D[i].re = s->D[i].im = NAN;
            for (int i = 0; i < n; i++) s->T[i].re = s->T[i].im = NAN;
            char line[UCI_MSG + 32];
            snprintf(line, sizeof line, "line at %g Hz: %s", f, msg);
            report(s, line);
        } else if (strncmp(s->status, "line", 4) == 0) {
            report(s, "");
        }
        if (!s->warned_range && (f < s->c.f_lo * (1 - 1e-12) || f > s->c.f_hi * (1 + 1e-12))) {
            logf_(s, fmi2Warning, "logStatusWarning", "%g Hz is outside the declared validity %g ... %g Hz (said once "
                  "per instance)", f, s->c.f_lo, s->c.f_hi);
            s->warned_range = 1;
        }
        for (int i = 0; i < n * n; i++) {
            s->real[s->L.D + i] = s->D[i].re;
            s->real[s->L.D + n * n + i] = s->D[i].im;
        }
        for (int i = 0; i < n; i++) {
            s->real[s->L.T + i] = s->T[i].re;
            s->real[s->L.T + n + i] = s->T[i].im;
        }
        s->real[VR_ECHO] = f;
        s->key = f;
        s->dirty = 0;
    }
    for (int i = 0; i < n; i++) { /* F = D u + T */
        double re = s->T[i].re, im = s->T[i].im;
        for (int j = 0; j < n; j++) {
            const cplx d = s->D[i * n + j];
            double ur = s->real[s->L.u + j], ui = s->real[s->L.u + n + j];
            re += d.re * ur - d.im * ui;
            im += d.re * ui + d.im * ur;
        }
        s->real[s->L.F + i] = re;
        s->real[s->L.F + n + i] = im;
    }
}

static int is_real(const Instance *s, fmi2ValueReference vr) {
    if (vr == VR_FREQ || vr == VR_ECHO || vr == VR_FMIN || vr == VR_FMAX) return 1;
    if (vr >= UCI_HEAD && vr < (fmi2ValueReference)s->L.interfaces) return 1;
    if (vr >= (fmi2ValueReference)s->L.interfaces && vr < (fmi2ValueReference)s->L.loads) return (vr - s->L.interfaces) % UCI_IFACE_STRIDE != 0;
    return 0;
}

/* Why value reference r cannot be set, naming the variable (fmus/variables.py: the counts, the declared range,
 * the interfaces' names, reference points and axes and the load names are constants; D, T, F, the echo and
 * the status are outputs). */
static void refuse_set(Instance *s, fmi2ValueReference r) {
    char name[64];
    const char *what = "a constant of this FMU (what it was built with)";
    int n = s->n, i = (int)r;
    if (r == VR_NIF || r == VR_NLOADS || r == VR_FMIN || r == VR_FMAX) snprintf(name, sizeof name, "%s", HEAD_NAMES[r]);
    else if (r == VR_ECHO || r == VR_STATUS) snprintf(name, sizeof name, "%s", HEAD_NAMES[r]), what = "an output";
    else if (i >= s->L.D && i < s->L.u) {
        int k = i - s->L.D, part = k / (n * n) % 2;
        if (k < 2 * n * n) snprintf(name, sizeof name, "D_%s[%d,%d]", part ? "im" : "re", k % (n * n) / n + 1, k % n + 1);
        else snprintf(name, sizeof name, "T_%s[%d]", (k - 2 * n * n) / n ? "im" : "re", (k - 2 * n * n) % n + 1);
        what = "an output";
    } else if (i >= s->L.F && i < s->L.interfaces)
        snprintf(name, sizeof name, "F_%s[%d]", (i - s->L.F) / n ? "im" : "re", (i - s->L.F) % n + 1), what = "an output";
    else if (i >= s->L.interfaces && i < s->L.loads) {
        int k = (i - s->L.interfaces) / UCI_IFACE_STRIDE, j = (i - s->L.interfaces) % UCI_IFACE_STRIDE;
        if (j == UCI_IFACE_NAME) snprintf(name, sizeof name, "interface_name[%d]", k + 1);
        else if (j < UCI_IFACE_AXES) snprintf(name, sizeof name, "interface_ref[%d,%d]", k + 1, j - UCI_IFACE_REF + 1);
        else snprintf(name, sizeof name, "interface_axes[%d,%d,%d]", k + 1, (j - UCI_IFACE_AXES) / 3 + 1, (j - UCI_IFACE_AXES) % 3 + 1);
    } else if (i >= s->L.loads && i < s->L.loads + s->c.n_loads)
        snprintf(name, sizeof name, "load_name[%d]", i - s->L.loads + 1);
    else {
        logf_(s, fmi2Error, "logStatusError", "value reference %u is not a settable variable of this type", r);
        return;
    }
    snprintf(s->status, sizeof s->status, "%s is %s: it cannot be set", name, what);
    logf_(s, fmi2Error, "logStatusError", "%s", s->status);
}

/* -- FMI functions --------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)c, (void)on, (void)n, (void)cats;
    return fmi2OK;
}

/* The local path of resources/component.res from an FMI 2.0 resource location (a file URI, RFC 8089):
 * file:///path, file://localhost/path or file:/path, percent-escapes decoded (spaces, non-ASCII names as
 * UTF-8), a Windows drive letter kept (file:///C:/x -> C:/x). NULL (and why in msg) for anything else. */
static int hexval(char c) {
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

static char *resource_path(const char *uri, char *msg) {
    const char *p = uri;
    if (strncmp(p, "file:///", 8) == 0) p += 7;
    else if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
    else if (strncmp(p, "file:/", 6) == 0 && strncmp(p, "file://", 7) != 0) p += 5;
    else {
        snprintf(msg, UCI_MSG, "resource location '%.200s' is not a local file URI (file:///path, "
                 "file://localhost/path or file:/path)", uri);
        return NULL;
    }
    size_t len = strlen(p);
    char *out = (char *)malloc(len + 32);
    if (!out) return snprintf(msg, UCI_MSG, "out of memory"), NULL;
    size_t k = 0;
    for (size_t i = 0; i < len; i++) { /* percent-decoding */
        if (p[i] != '%') {
            out[k++] = p[i];
            continue;
        }
        int hi = i + 2 < len ? hexval(p[i + 1]) : -1, lo = i + 2 < len ? hexval(p[i + 2]) : -1;
        if (hi < 0 || lo < 0 || (hi == 0 && lo == 0)) {
            snprintf(msg, UCI_MSG, "resource location '%.200s' has a malformed percent-escape", uri);
            free(out);
            return NULL;
        }
        out[k++] = (char)(16 * hi + lo);
        i += 2;
    }
    out[k] = 0;
    if (k >= 3 && out[0] == '/' && ((out[1] >= 'A' && out[1] <= 'Z') || (out[1] >= 'a' && out[1] <= 'z')) && out[2] == ':')
        memmove(out, out + 1, k--); /* /C:/x -> C:/x */
    while (k > 1 && out[k - 1] == '/') k--;
    strcpy(out + k, "/component.res");
    return out;
}

/* The variables' values right after fmi2Instantiate (also what fmi2Reset returns to): the start values of
 * the model description, the component as its resource describes it. */
static void instantiated_state(Instance *s) {
    memset(s->real, 0, sizeof(double) * (size_t)s->nvr);
    s->real[VR_FREQ] = s->c.f_lo;
    s->real[VR_FMIN] = s->c.f_lo;
    s->real[VR_FMAX] = s->c.f_hi;
    for (int k = 0; k < s->nt; k++) s->real[UCI_HEAD + k] = s->c.tun_values[k];
    for (int k = 0; k < s->c.n_if; k++) {
        for (int j = 0; j < 3; j++) s->real[s->L.interfaces + UCI_IFACE_STRIDE * k + UCI_IFACE_REF + j] = s->c.iface_ref[3 * k + j];
        for (int j = 0; j < 9; j++) s->real[s->L.interfaces + UCI_IFACE_STRIDE * k + UCI_IFACE_AXES + j] = s->c.iface_axes[9 * k + j];
    }
    s->load_case = 1;
    s->time_is_frequency = 1; /* its start value (fmus/variables.py): a plain simulation is the spectrum */
    s->initialized = 0;
    s->warned_range = 0;
    s->start_time = 0.0;
    s->key = 0.0;
    s->status[0] = 0;
    s->dirty = 1;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)guid, (void)visible, (void)logging;
    Instance *s = (Instance *)calloc(1, sizeof(Instance));
    if (!s) return NULL;
    s->logger = cb ? cb->logger : NULL;
    s->env = cb ? cb->componentEnvironment : NULL;
    s->name = copy(name ? name : "uci");
    if (type != fmi2CoSimulation) {
        logf_(s, fmi2Error, "logStatusError", "this FMU is co-simulation only");
        free(s->name), free(s);
        return NULL;
    }
    if (!resources) {
        logf_(s, fmi2Error, "logStatusError", "no resource location given: the FMU needs resources/component.res");
        free(s->name), free(s);
        return NULL;
    }
    char msg[UCI_MSG];
    char *path = resource_path(resources, msg);
    int bad = !path || uci_resource_load(&s->res, path, msg) || uci_component_init(&s->c, &s->res, msg);
    free(path);
    if (bad) {
        logf_(s, fmi2Error, "logStatusError", "%s", msg);
        uci_component_free(&s->c), uci_resource_free(&s->res), free(s->name), free(s);
        return NULL;
    }
    s->n = s->c.n;
    s->nt = s->c.n_tun;
    int variants = s->c.kind->set_variants != NULL;
    uci_layout(&s->L, s->n, s->nt, s->c.n_if, s->c.n_loads, variants);
    s->nvr = s->L.count;
    s->vr_V = variants ? s->L.variants : -1;
    s->real = (double *)calloc(s->nvr, sizeof(double));
    s->D = (cplx *)calloc(s->n * s->n, sizeof(cplx));
    s->T = (cplx *)calloc(s->n, sizeof(cplx));
    instantiated_state(s);
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *s = (Instance *)c;
    if (!s) return;
    uci_component_free(&s->c);
    uci_resource_free(&s->res);
    free(s->real), free(s->D), free(s->T), free(s->name), free(s);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined, (void)tol, (void)stop_defined, (void)stop;
    ((Instance *)c)->start_time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *s = (Instance *)c;
    if (s->time_is_frequency) s->real[VR_FREQ] = s->start_time;
    s->initialized = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) { /* FMI 2.0: back to the state after fmi2Instantiate */
    Instance *s = (Instance *)c;
    char msg[UCI_MSG];
    UciComponent fresh; /* tunables, load case and rubber-variant spectra as the resource has them */
    if (uci_component_init(&fresh, &s->res, msg)) { /* the old component stays whole */
        uci_component_free(&fresh);
        logf_(s, fmi2Error, "logStatusError", "reset: %s", msg);
        return fmi2Error;
    }
    uci_component_free(&s->c);
    s->c = fresh;
    instantiated_state(s);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *s = (Instance *)c;
    int updated = 0;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= (fmi2ValueReference)s->nvr || !is_real(s, vr[k])) {
            logf_(s, fmi2Error, "logStatusError", "value reference %u is not a Real variable", vr[k]);
            return fmi2Error;
        }
        if (!updated && (vr[k] == VR_ECHO || (vr[k] >= (fmi2ValueReference)s->L.D && vr[k] < (fmi2ValueReference)s->L.u) ||
                         (vr[k] >= (fmi2ValueReference)s->L.F && vr[k] < (fmi2ValueReference)s->L.interfaces))) {
            update(s);
            updated = 1;
        }
        value[k] = s->real[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *s = (Instance *)c;
    fmi2Status status = fmi2OK;
    for (size_t k = 0; k < nvr; k++) {
        fmi2ValueReference r = vr[k];
        if (r == VR_FREQ || (r >= (fmi2ValueReference)s->L.u && r < (fmi2ValueReference)s->L.F)) {
            s->real[r] = value[k];
        } else if (r >= UCI_HEAD && r < (fmi2ValueReference)s->L.D) {
            char msg[UCI_MSG], line[UCI_MSG + 96];
            if (uci_set_tunable(&s->c, (int)(r - UCI_HEAD), value[k], msg)) {
                snprintf(line, sizeof line, "%s = %g refused: %s", s->c.tun_names[r - UCI_HEAD], value[k], msg);
                report(s, line);
                status = fmi2Warning;
            } else {
                s->real[r] = value[k];
                report(s, "");
                s->dirty = 1;
            }
        } else {
            refuse_set(s, r);
            return fmi2Error;
        }
    }
    return status;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *s = (Instance *)c;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] == VR_NIF) value[k] = s->c.n_if;
        else if (vr[k] == VR_NLOADS) value[k] = s->c.n_loads;
        else if (vr[k] == VR_LOAD) value[k] = s->load_case;
        else {
            logf_(s, fmi2Error, "logStatusError", "value reference %u is not an Integer variable", vr[k]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance *s = (Instance *)c;
    fmi2Status status = fmi2OK;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_LOAD) {
            refuse_set(s, vr[k]);
            return fmi2Error;
        }
        char msg[UCI_MSG];
        if (uci_set_load(&s->c, value[k], msg)) {
            report(s, msg);
            status = fmi2Warning;
        } else {
            s->load_case = value[k];
            report(s, "");
            s->dirty = 1;
        }
    }
    return status;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Instance *s = (Instance *)c;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_TIME && (s->vr_V < 0 || vr[k] != (fmi2ValueReference)s->vr_V)) {
            logf_(s, fmi2Error, "logStatusError", "value reference %u is not a Boolean variable", vr[k]);
            return fmi2Error;
        }
        value[k] = vr[k] == VR_TIME ? s->time_is_frequency : s->c.variants;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Instance *s = (Instance *)c;
    fmi2Status status = fmi2OK;
    for (size_t k = 0; k < nvr; k++) {
        if (s->vr_V >= 0 && vr[k] == (fmi2ValueReference)s->vr_V) {
            char msg[UCI_MSG];
            if (uci_set_variants(&s->c, value[k] != fmi2False, msg)) {
                report(s, msg);
                status = fmi2Warning;
            }
            s->dirty = 1;
            continue;
        }
        if (vr[k] != VR_TIME) {
            logf_(s, fmi2Error, "logStatusError", "value reference %u is not a Boolean variable", vr[k]);
            return fmi2Error;
        }
        s->time_is_frequency = value[k] != fmi2False;
    }
    return status;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance *s = (Instance *)c;
    for (size_t k = 0; k < nvr; k++) {
        fmi2ValueReference r = vr[k];
        if (r == VR_STATUS) value[k] = s->status;
        else if (r >= (fmi2ValueReference)s->L.interfaces && r < (fmi2ValueReference)s->L.loads && (r - s->L.interfaces) % UCI_IFACE_STRIDE == 0)
            value[k] = s->c.iface_names[(r - s->L.interfaces) / UCI_IFACE_STRIDE];
        else if (r >= (fmi2ValueReference)s->L.loads && r < (fmi2ValueReference)(s->L.loads + s->c.n_loads))
            value[k] = s->c.load_names[r - s->L.loads];
        else {
            logf_(s, fmi2Error, "logStatusError", "value reference %u is not a String variable", r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)value;
    if (nvr == 0) return fmi2OK;
    refuse_set((Instance *)c, vr[0]); /* no String variable of this FMU is settable */
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    (void)no_prior;
    Instance *s = (Instance *)c;
    if (s->time_is_frequency) s->real[VR_FREQ] = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

static fmi2Status unsupported(fmi2Component c, const char *what) {
    if (c) logf_((Instance *)c, fmi2Error, "logStatusError", "%s is not supported by this FMU", what);
    return fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) { (void)st; return unsupported(c, "fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) { (void)st; return unsupported(c, "fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) { (void)st; return unsupported(c, "fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *n) {
    (void)st, (void)n;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n) {
    (void)st, (void)b, (void)n;
    return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st) {
    (void)b, (void)n, (void)st;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetStringStatus");
}
