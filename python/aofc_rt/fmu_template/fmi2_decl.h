/* The part of the FMI 2.0 C interface that fmi2_cs.c implements: the co-simulation functions and
   those common to both interface types, with the types they take. Written for this project; the
   names, types and signatures are the standard's (tests/python/test_fmi_headers.py builds the
   wrapper against the standard's own headers and requires the same object code), the layout and
   the words are not. Model-exchange-only declarations are left out: the FMU does not provide them.

   Built for Linux with GCC or Clang, like the rest of the FMU: the functions are exported by default
   visibility while everything else in the shared object stays hidden (-fvisibility=hidden). */
#ifndef AOFC_FMI2_DECL_H
#define AOFC_FMI2_DECL_H

#include <stddef.h>

#if defined(__GNUC__)
#define AOFC_FMI2_API __attribute__((visibility("default")))
#else
#define AOFC_FMI2_API
#endif

/* What getTypesPlatform and getVersion answer. */
#define fmi2TypesPlatform "default"
#define fmi2Version "2.0"

/* Scalars, handles and byte strings. */
typedef void *fmi2Component;            /* the instance, as the FMU hands it out */
typedef void *fmi2ComponentEnvironment; /* the importer's pointer, handed back to its logger */
typedef void *fmi2FMUstate;             /* a saved state, owned by the FMU */
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;

#define fmi2True 1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;

/* The importer's services, passed to fmi2Instantiate. */
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                                   fmi2String category, fmi2String format, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t count, size_t size);
typedef void (*fmi2CallbackFreeMemory)(void *memory);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment env, fmi2Status status);

#pragma pack(push, 8)
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
#pragma pack(pop)

/* Inquiry, logging and the instance's life. */
AOFC_FMI2_API const char *fmi2GetTypesPlatform(void);
AOFC_FMI2_API const char *fmi2GetVersion(void);
AOFC_FMI2_API fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]);
AOFC_FMI2_API fmi2Component fmi2Instantiate(fmi2String name, fmi2Type kind, fmi2String guid, fmi2String resources,
                                            const fmi2CallbackFunctions *callbacks, fmi2Boolean visible,
                                            fmi2Boolean logging);
AOFC_FMI2_API void fmi2FreeInstance(fmi2Component c);
AOFC_FMI2_API fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean has_tolerance, fmi2Real tolerance,
                                             fmi2Real start, fmi2Boolean has_stop, fmi2Real stop);
AOFC_FMI2_API fmi2Status fmi2EnterInitializationMode(fmi2Component c);
AOFC_FMI2_API fmi2Status fmi2ExitInitializationMode(fmi2Component c);
AOFC_FMI2_API fmi2Status fmi2Terminate(fmi2Component c);
AOFC_FMI2_API fmi2Status fmi2Reset(fmi2Component c);

/* Variable access by value reference. */
AOFC_FMI2_API fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]);
AOFC_FMI2_API fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        fmi2Integer value[]);
AOFC_FMI2_API fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        fmi2Boolean value[]);
AOFC_FMI2_API fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]);
AOFC_FMI2_API fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     const fmi2Real value[]);
AOFC_FMI2_API fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer value[]);
AOFC_FMI2_API fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Boolean value[]);
AOFC_FMI2_API fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2String value[]);

/* Saved states, in memory and as bytes. */
AOFC_FMI2_API fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state);
AOFC_FMI2_API fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state);
AOFC_FMI2_API fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state);
AOFC_FMI2_API fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size);
AOFC_FMI2_API fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size);
AOFC_FMI2_API fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                                 fmi2FMUstate *state);

/* Derivatives (not provided by this FMU: they refuse). */
AOFC_FMI2_API fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknowns[],
                                                      size_t n_unknowns, const fmi2ValueReference knowns[],
                                                      size_t n_knowns, const fmi2Real seed[],
                                                      fmi2Real sensitivity[]);
AOFC_FMI2_API fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                     const fmi2Integer order[], const fmi2Real value[]);
AOFC_FMI2_API fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                      const fmi2Integer order[], fmi2Real value[]);

/* Stepping and its status. */
AOFC_FMI2_API fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_rollback);
AOFC_FMI2_API fmi2Status fmi2CancelStep(fmi2Component c);
AOFC_FMI2_API fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status *value);
AOFC_FMI2_API fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value);
AOFC_FMI2_API fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Integer *value);
AOFC_FMI2_API fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *value);
AOFC_FMI2_API fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind, fmi2String *value);

#endif /* AOFC_FMI2_DECL_H */
