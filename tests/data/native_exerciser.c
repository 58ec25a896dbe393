/* Drives a native UCI component FMU compiled from its sources/ through everything a host may do, for the
 * memory and undefined-behaviour checks (tests/test_native_sources.py): instantiate (and a bad resource
 * location), every output over legal, out-of-range and invalid frequencies, every tunable set to a new and
 * to a refused value, every load case and one too many, rubber variants on and off, refused sets of
 * outputs and constants, strings, reset, free. Arguments: per FMU its resource URI, number of tunables and
 * 1 if it has rubber_variants. Prints one checksum line per FMU. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"
#include "uci_variables.h"

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e, (void)n, (void)s, (void)c, (void)m;
}

static double sweep(fmi2Component c, const UciLayout *L) {
    static const double hz[] = {0.0, 1.0, 37.5, 50.0, 999.0, 2000.0, 1e9, -1.0};
    double sum = 0.0, value;
    for (size_t k = 0; k < sizeof hz / sizeof hz[0]; k++) {
        fmi2ValueReference f = UCI_VR_FREQUENCY;
        fmi2SetReal(c, &f, 1, &hz[k]);
        for (int vr = L->D; vr < L->interfaces; vr++) {
            fmi2ValueReference r = (fmi2ValueReference)vr;
            if (fmi2GetReal(c, &r, 1, &value) != fmi2OK) return NAN;
            if (isfinite(value)) sum += fabs(value) * 1e-9;
        }
    }
    fmi2ValueReference f = UCI_VR_FREQUENCY;
    double nan = NAN;
    fmi2SetReal(c, &f, 1, &nan);
    fmi2GetReal(c, &f, 1, &value);
    return sum;
}

int main(int argc, char **argv) {
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    if (fmi2Instantiate("bad", fmi2CoSimulation, "", "file:///no/such/folder", &cb, fmi2False, fmi2False)) return 3;
    if (fmi2Instantiate("bad", fmi2CoSimulation, "", "http://x/%zz", &cb, fmi2False, fmi2False)) return 3;
    for (int a = 1; a + 2 < argc; a += 3) {
        int nt = atoi(argv[a + 1]), variants = atoi(argv[a + 2]);
        fmi2Component c = fmi2Instantiate("x", fmi2CoSimulation, "", argv[a], &cb, fmi2False, fmi2False);
        if (!c) return 4;
        fmi2ValueReference r[2] = {UCI_VR_N_INTERFACES, UCI_VR_N_LOADS};
        fmi2Integer counts[2];
        fmi2GetInteger(c, r, 2, counts);
        UciLayout L;
        uci_layout(&L, 6 * counts[0], nt, counts[0], counts[1], variants);
        fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        double sum = sweep(c, &L);
        for (int k = 0; k < nt; k++) { /* each tunable a little larger, then a refused value, then back */
            fmi2ValueReference t = (fmi2ValueReference)(L.tunables + k);
            double v0, v, bad = -1.0;
            fmi2GetReal(c, &t, 1, &v0);
            v = 1.05 * v0;
            fmi2SetReal(c, &t, 1, &v);
            sum += sweep(c, &L);
            fmi2SetReal(c, &t, 1, &bad);
            fmi2SetReal(c, &t, 1, &v0);
        }
        for (fmi2Integer k = 0; k <= counts[1] + 1; k++) {
            fmi2ValueReference l = UCI_VR_LOAD_CASE;
            fmi2SetInteger(c, &l, 1, &k);
            sum += sweep(c, &L);
        }
        if (variants) {
            fmi2ValueReference v = (fmi2ValueReference)L.variants;
            fmi2Boolean on = fmi2True, off = fmi2False;
            fmi2SetBoolean(c, &v, 1, &on);
            sum += sweep(c, &L) + sweep(c, &L);
            for (int k = 0; k < nt; k++) {
                fmi2ValueReference t = (fmi2ValueReference)(L.tunables + k);
                double v0, v1;
                fmi2GetReal(c, &t, 1, &v0);
                v1 = 0.2 * v0; /* a much softer rubber: the spectra's check again */
                fmi2SetReal(c, &t, 1, &v1);
                sum += sweep(c, &L);
                fmi2SetReal(c, &t, 1, &v0);
            }
            fmi2SetBoolean(c, &v, 1, &off);
            sum += sweep(c, &L);
        }
        fmi2ValueReference d = (fmi2ValueReference)L.D, n_loads = UCI_VR_N_LOADS, name = (fmi2ValueReference)L.interfaces;
        fmi2Real x = 1.0;
        fmi2Integer i = 7;
        fmi2String s = "renamed", got;
        if (fmi2SetReal(c, &d, 1, &x) != fmi2Error || fmi2SetInteger(c, &n_loads, 1, &i) != fmi2Error ||
            fmi2SetString(c, &name, 1, &s) != fmi2Error)
            return 5;
        fmi2GetString(c, &name, 1, &got);
        fmi2ValueReference st = UCI_VR_STATUS_MESSAGE;
        fmi2GetString(c, &st, 1, &got);
        if (fmi2Reset(c) != fmi2OK) return 6;
        sum += sweep(c, &L);
        fmi2DoStep(c, 0.0, 10.0, fmi2True);
        sum += sweep(c, &L);
        fmi2Terminate(c);
        fmi2FreeInstance(c);
        printf("%s %.6e\n", argv[a], sum);
    }
    return 0;
}
