/* The FMI 3.0 C interface as fmi3_cs.c implements it: every function of the standard (importers such
   as fmpy look each one up, so the FMU provides them all, most of them refusing) and the types they
   take. Written for this project; the names, types and signatures are the standard's
   (tests/python/test_fmi_headers.py builds the wrapper against the standard's own headers and
   requires the same object code), the layout and the words are not.

   Built for Linux with GCC or Clang, like the rest of the FMU: the functions are exported by default
   visibility while everything else in the shared object stays hidden (-fvisibility=hidden). */
#ifndef AOFC_FMI3_DECL_H
#define AOFC_FMI3_DECL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__)
#define AOFC_FMI3_API __attribute__((visibility("default")))
#else
#define AOFC_FMI3_API
#endif

/* What getVersion answers. */
#define fmi3Version "3.0"

/* Handles. */
typedef void *fmi3Instance;            /* the instance, as the FMU hands it out */
typedef void *fmi3InstanceEnvironment; /* the importer's pointer, handed back to its callbacks */
typedef void *fmi3FMUState;            /* a saved state, owned by the FMU */

/* Variable types: fixed-width numbers, a C bool, strings, binaries and clocks. */
typedef uint32_t fmi3ValueReference;
typedef float fmi3Float32;
typedef double fmi3Float64;
typedef int8_t fmi3Int8;
typedef uint8_t fmi3UInt8;
typedef int16_t fmi3Int16;
typedef uint16_t fmi3UInt16;
typedef int32_t fmi3Int32;
typedef uint32_t fmi3UInt32;
typedef int64_t fmi3Int64;
typedef uint64_t fmi3UInt64;
typedef bool fmi3Boolean;
typedef char fmi3Char;
typedef const fmi3Char *fmi3String;
typedef uint8_t fmi3Byte;
typedef const fmi3Byte *fmi3Binary;
typedef bool fmi3Clock;

#define fmi3True true
#define fmi3False false

typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef enum { fmi3Independent, fmi3Constant, fmi3Fixed, fmi3Tunable, fmi3Discrete, fmi3Dependent } fmi3DependencyKind;
typedef enum { fmi3IntervalNotYetKnown, fmi3IntervalUnchanged, fmi3IntervalChanged } fmi3IntervalQualifier;

/* The importer's callbacks, passed at instantiation (the preemption locks take no prototype). */
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                                       fmi3String message);
typedef void (*fmi3ClockUpdateCallback)(fmi3InstanceEnvironment env);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment env, fmi3Float64 time, fmi3Boolean can_set,
                                               fmi3Boolean can_get, fmi3Boolean step_finished,
                                               fmi3Boolean can_return_early, fmi3Boolean *return_early,
                                               fmi3Float64 *return_time);
typedef void (*fmi3LockPreemptionCallback)();
typedef void (*fmi3UnlockPreemptionCallback)();

/* Inquiry, logging and the instance's life. */
AOFC_FMI3_API const char *fmi3GetVersion(void);
AOFC_FMI3_API fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String categories[]);
AOFC_FMI3_API fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources,
                                                        fmi3Boolean visible, fmi3Boolean logging,
                                                        fmi3InstanceEnvironment env, fmi3LogMessageCallback log);
AOFC_FMI3_API fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                                       fmi3Boolean visible, fmi3Boolean logging,
                                                       fmi3Boolean event_mode, fmi3Boolean early_return,
                                                       const fmi3ValueReference intermediate[], size_t n_intermediate,
                                                       fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                                       fmi3IntermediateUpdateCallback update);
AOFC_FMI3_API fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token,
                                                             fmi3String resources, fmi3Boolean visible,
                                                             fmi3Boolean logging, fmi3InstanceEnvironment env,
                                                             fmi3LogMessageCallback log,
                                                             fmi3ClockUpdateCallback clock_update,
                                                             fmi3LockPreemptionCallback lock,
                                                             fmi3UnlockPreemptionCallback unlock);
AOFC_FMI3_API void fmi3FreeInstance(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean has_tolerance,
                                                     fmi3Float64 tolerance, fmi3Float64 start, fmi3Boolean has_stop,
                                                     fmi3Float64 stop);
AOFC_FMI3_API fmi3Status fmi3ExitInitializationMode(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3EnterEventMode(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3Terminate(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3Reset(fmi3Instance c);

/* Variable access by value reference: one getter and one setter per type, all of one shape. */
#define AOFC_FMI3_ACCESS(T)                                                                                    \
    AOFC_FMI3_API fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,           \
                                         fmi3##T values[], size_t n_values);                                  \
    AOFC_FMI3_API fmi3Status fmi3Set##T(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,           \
                                         const fmi3##T values[], size_t n_values);
AOFC_FMI3_ACCESS(Float32)
AOFC_FMI3_ACCESS(Float64)
AOFC_FMI3_ACCESS(Int8)
AOFC_FMI3_ACCESS(UInt8)
AOFC_FMI3_ACCESS(Int16)
AOFC_FMI3_ACCESS(UInt16)
AOFC_FMI3_ACCESS(Int32)
AOFC_FMI3_ACCESS(UInt32)
AOFC_FMI3_ACCESS(Int64)
AOFC_FMI3_ACCESS(UInt64)
AOFC_FMI3_ACCESS(Boolean)
AOFC_FMI3_ACCESS(String)
#undef AOFC_FMI3_ACCESS
AOFC_FMI3_API fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr, size_t sizes[],
                                       fmi3Binary values[], size_t n_values);
AOFC_FMI3_API fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                       const size_t sizes[], const fmi3Binary values[], size_t n_values);
AOFC_FMI3_API fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr, fmi3Clock values[]);
AOFC_FMI3_API fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                      const fmi3Clock values[]);

/* Dependencies between variables. */
AOFC_FMI3_API fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n);
AOFC_FMI3_API fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                                     size_t dependent_elements[], fmi3ValueReference independents[],
                                                     size_t independent_elements[], fmi3DependencyKind kinds[],
                                                     size_t n);

/* Saved states, in memory and as bytes. */
AOFC_FMI3_API fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state);
AOFC_FMI3_API fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state);
AOFC_FMI3_API fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state);
AOFC_FMI3_API fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size);
AOFC_FMI3_API fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[], size_t size);
AOFC_FMI3_API fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size,
                                                 fmi3FMUState *state);

/* Partial derivatives. */
AOFC_FMI3_API fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                                      size_t n_unknowns, const fmi3ValueReference knowns[],
                                                      size_t n_knowns, const fmi3Float64 seed[], size_t n_seed,
                                                      fmi3Float64 sensitivity[], size_t n_sensitivity);
AOFC_FMI3_API fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                                  size_t n_unknowns, const fmi3ValueReference knowns[],
                                                  size_t n_knowns, const fmi3Float64 seed[], size_t n_seed,
                                                  fmi3Float64 sensitivity[], size_t n_sensitivity);

/* Configuration mode and clocks. */
AOFC_FMI3_API fmi3Status fmi3EnterConfigurationMode(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3ExitConfigurationMode(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                                fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]);
AOFC_FMI3_API fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                                 fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                                 fmi3IntervalQualifier qualifiers[]);
AOFC_FMI3_API fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                             fmi3Float64 shifts[]);
AOFC_FMI3_API fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                              fmi3UInt64 counters[], fmi3UInt64 resolutions[]);
AOFC_FMI3_API fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                                const fmi3Float64 intervals[]);
AOFC_FMI3_API fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                                 const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]);
AOFC_FMI3_API fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                             const fmi3Float64 shifts[]);
AOFC_FMI3_API fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                              const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]);
AOFC_FMI3_API fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needs_update, fmi3Boolean *terminate,
                                                  fmi3Boolean *nominals_changed, fmi3Boolean *values_changed,
                                                  fmi3Boolean *next_time_defined, fmi3Float64 *next_time);

/* Model exchange. */
AOFC_FMI3_API fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean no_rollback,
                                                     fmi3Boolean *enter_event_mode, fmi3Boolean *terminate);
AOFC_FMI3_API fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time);
AOFC_FMI3_API fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n);
AOFC_FMI3_API fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n);
AOFC_FMI3_API fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 indicators[], size_t n);
AOFC_FMI3_API fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n);
AOFC_FMI3_API fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t n);
AOFC_FMI3_API fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n);
AOFC_FMI3_API fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n);

/* Co-simulation. */
AOFC_FMI3_API fmi3Status fmi3EnterStepMode(fmi3Instance c);
AOFC_FMI3_API fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n_vr,
                                                  const fmi3Int32 orders[], fmi3Float64 values[], size_t n_values);
AOFC_FMI3_API fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean no_rollback,
                                    fmi3Boolean *event_needed, fmi3Boolean *terminate, fmi3Boolean *early_return,
                                    fmi3Float64 *last_time);

/* Scheduled execution. */
AOFC_FMI3_API fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clock, fmi3Float64 time);

#endif /* AOFC_FMI3_DECL_H */
