/* The frequency signal of a UCI system archive (SSP): an FMI 2.0 co-simulation FMU with one output,
 * frequency [Hz] = the communication time (the start time after initialisation, t + h after each step).
 * Every component FMU's frequency input is wired to it, so the system's signal flow is complete in any
 * SSP host; the components, with time_is_frequency true, compute the same line from the time. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    double frequency;
} Sweep;

static fmi2Status refuse(fmi2Component c, const char *what) {
    Sweep *s = (Sweep *)c;
    if (s && s->logger) s->logger(s->env, "frequency_sweep", fmi2Error, "logStatusError", "%s", what);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)name, (void)guid, (void)resources, (void)visible, (void)logging;
    if (type != fmi2CoSimulation) {
        if (cb && cb->logger) cb->logger(cb->componentEnvironment, "frequency_sweep", fmi2Error, "logStatusError",
                                         "%s", "this FMU is co-simulation only");
        return NULL;
    }
    Sweep *s = (Sweep *)calloc(1, sizeof(Sweep));
    if (!s) return NULL;
    s->logger = cb ? cb->logger : NULL;
    s->env = cb ? cb->componentEnvironment : NULL;
    return s;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)c, (void)on, (void)n, (void)cats;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined, (void)tol, (void)stop_defined, (void)stop;
    ((Sweep *)c)->frequency = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    ((Sweep *)c)->frequency = 0.0;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != 0) return refuse(c, "not a Real variable of this FMU (its only one is frequency, 0)");
        value[k] = ((Sweep *)c)->frequency;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    (void)vr, (void)value;
    return nvr ? refuse(c, "frequency is an output: it cannot be set") : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    (void)no_prior;
    ((Sweep *)c)->frequency = t + h;
    return fmi2OK;
}

#define NONE(name, args, use)                                                                          \
    fmi2Status name args {                                                                                   \
        use;                                                                                                 \
        return refuse(c, #name " is not supported by this FMU");                                            \
    }
NONE(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference v[], size_t n, fmi2Integer x[]), ((void)v, (void)n, (void)x))
NONE(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference v[], size_t n, const fmi2Integer x[]), ((void)v, (void)n, (void)x))
NONE(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference v[], size_t n, fmi2Boolean x[]), ((void)v, (void)n, (void)x))
NONE(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference v[], size_t n, const fmi2Boolean x[]), ((void)v, (void)n, (void)x))
NONE(fmi2GetString, (fmi2Component c, const fmi2ValueReference v[], size_t n, fmi2String x[]), ((void)v, (void)n, (void)x))
NONE(fmi2SetString, (fmi2Component c, const fmi2ValueReference v[], size_t n, const fmi2String x[]), ((void)v, (void)n, (void)x))
NONE(fmi2CancelStep, (fmi2Component c), (void)0)
NONE(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (void)s)
NONE(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (void)s)
NONE(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (void)s)
NONE(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n), ((void)s, (void)n))
NONE(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), ((void)s, (void)b, (void)n))
NONE(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s), ((void)s, (void)b, (void)n))
NONE(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu,
     const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]),
     ((void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz))
NONE(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference v[], size_t n, const fmi2Integer o[],
     const fmi2Real x[]), ((void)v, (void)n, (void)o, (void)x))
NONE(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference v[], size_t n, const fmi2Integer o[],
     fmi2Real x[]), ((void)v, (void)n, (void)o, (void)x))
NONE(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), ((void)k, (void)v))
NONE(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real *v), ((void)k, (void)v))
NONE(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v), ((void)k, (void)v))
NONE(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v), ((void)k, (void)v))
NONE(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v), ((void)k, (void)v))
