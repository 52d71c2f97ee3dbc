/* A DCML model as an FMI 2.0 FMU (Model Exchange and Co-Simulation): the FMI 2 functions over the shared
   part (dcml_fmu_core.c). No events, no FMU state; a function the FMU does not provide returns fmi2Error
   with a logged message. */

#include "dcml_sim.c"
#include "dcml_fmu_model.h"
#ifdef DCML_STANDARD_HEADERS
#include "fmi2Functions.h"
#else
#include "dcml_fmi2.h"
#endif
#include "dcml_fmu_core.c"

typedef struct {
    fmu_t core; /* first: an instance is its core */
    char name[128];
    fmi2CallbackLogger log;
    fmi2ComponentEnvironment env;
} inst_t;

/* The logger's message is a format (FMI 2.0, 2.1.5): the text is passed with each % doubled and no
   arguments, so that an importer that formats it and one that prints it as it is both show the text. */
static void emit(fmu_t *m, int error, const char *text)
{
    inst_t *c = (inst_t *)m;
    char format[1024];
    size_t n = 0;
    for (const char *s = text; *s && n + 2 < sizeof format; s++) {
        if (*s == '%') format[n++] = '%';
        format[n++] = *s;
    }
    format[n] = '\0';
    if (c->log && (error || m->logging))
        c->log(c->env, c->name, error ? fmi2Error : fmi2OK, error ? "logStatusError" : "logEvents", format);
}

static fmi2Status done(int result) { return result == 0 ? fmi2OK : fmi2Error; }

#define INSTANCE()                                                                                                  \
    inst_t *ci = (inst_t *)c;                                                                                       \
    if (ci == NULL) return fmi2Error;                                                                               \
    fmu_t *m = &ci->core;                                                                                           \
    (void)m

static fmi2Status unsupported(fmi2Component c, const char *what)
{
    INSTANCE();
    return done(fmu_unsupported(m, what));
}

const char *fmi2GetTypesPlatform(void) { return "default"; }

const char *fmi2GetVersion(void) { return "2.0"; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[])
{
    INSTANCE();
    (void)nCategories, (void)categories;
    m->logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation, (void)visible;
    if (functions == NULL || functions->logger == NULL) return NULL;
    inst_t *ci = (inst_t *)calloc(1, sizeof(inst_t));
    if (ci == NULL) return NULL;
    ci->core.emit = emit;
    ci->core.cs = fmuType == fmi2CoSimulation;
    ci->core.logging = loggingOn ? 1 : 0;
    ci->log = functions->logger;
    ci->env = functions->componentEnvironment;
    snprintf(ci->name, sizeof ci->name, "%s", instanceName ? instanceName : "");
    if (fmu_start(&ci->core, fmuGUID, "GUID")) {
        free(ci);
        return NULL;
    }
    return ci;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    INSTANCE();
    (void)stopTimeDefined, (void)stopTime;
    return done(fmu_setup(m, toleranceDefined, tolerance, startTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    INSTANCE();
    m->mode = MODE_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    INSTANCE();
    fmu_exit_initialization(m);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    INSTANCE();
    m->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    INSTANCE();
    fmu_reset(m);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    INSTANCE();
    return done(fmu_get_reals(m, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    INSTANCE();
    for (size_t i = 0; i < nvr; i++)
        if (fmu_get_int(m, vr[i], &value[i])) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    (void)vr, (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetBoolean (no such variable)");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)vr, (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetString (no such variable)");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    INSTANCE();
    return done(fmu_set_reals(m, vr, nvr, value));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    INSTANCE();
    for (size_t i = 0; i < nvr; i++)
        if (fmu_set_int(m, vr[i], value[i])) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)vr, (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetBoolean (no such variable)");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)vr, (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetString (no such variable)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate, (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    (void)FMUstate, (void)serializedState, (void)size;
    return unsupported(c, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    (void)serializedState, (void)size, (void)FMUstate;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    INSTANCE();
    return done(fmu_directional(m, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown));
}

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    INSTANCE();
    m->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    INSTANCE();
    if (eventInfo == NULL) return fmi2Error;
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    INSTANCE();
    m->mode = MODE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    INSTANCE();
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    INSTANCE();
    m->t = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    INSTANCE();
    return done(fmu_set_states(m, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    INSTANCE();
    return done(fmu_derivatives(m, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    (void)eventIndicators;
    return ni == 0 ? fmi2OK : unsupported(c, "event indicators (the model has none)");
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    INSTANCE();
    return done(fmu_get_states(m, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    INSTANCE();
    return done(fmu_nominals(m, x_nominal, nx));
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)order, (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetRealInputDerivatives (canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)order, (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder is 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    INSTANCE();
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!m->cs || m->mode != MODE_STEP) {
        fmu_log(m, 1, "fmi2DoStep before fmi2ExitInitializationMode");
        return fmi2Error;
    }
    return done(fmu_do_step(m, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (no asynchronous steps)"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s, (void)value;
    return unsupported(c, "fmi2GetStatus (no asynchronous steps)");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    INSTANCE();
    if (s == fmi2LastSuccessfulTime && value) {
        *value = m->t;
        return fmi2OK;
    }
    return unsupported(c, "fmi2GetRealStatus of this kind");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s, (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    return unsupported(c, "fmi2GetBooleanStatus of this kind");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s, (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}
