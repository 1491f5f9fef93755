/* hydtune's deploy runtime as a C99 ABI: a tuned controller file ("hydtune.controller/1") run
 * on a rig, for C programs, PLC runtimes, LabVIEW, TwinCAT, Simulink S-functions and ctypes.
 *
 * The same code and the same commands as the C++ hydtune::deploy::Runtime (bit for bit): each
 * function here forwards to it. Load reads the file once and may allocate; step, step_setpoint,
 * start and reset allocate nothing, take no lock and never fail (a bad sample is a fault bit and
 * the safe command). No C++ exception crosses this interface.
 *
 * Units are SI: lengths [m], pressures [Pa], time [s]. A channel a rig does not measure is NaN:
 * a three-way rig gives pc and sets pa = pb = NAN; a four-way rig gives pa and pb, pc = NAN.
 * One handle per control loop; a handle is not safe to use from two threads at once. */
#ifndef HYDTUNE_RUNTIME_H
#define HYDTUNE_RUNTIME_H

#include <stddef.h>

#if defined(HYDTUNE_RUNTIME_BUILD)
#define HYDTUNE_API __attribute__((visibility("default")))
#else
#define HYDTUNE_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hydtune_runtime hydtune_runtime;

/* What a rig measures at a sample (SI; NaN = absent). No velocities: the law's observer
 * estimates them. */
typedef struct {
  double x;  /* actuator length [m] (absolute, retracted_length + extension) */
  double pc; /* control pressure [Pa] (three-way rig) */
  double ps; /* supply pressure [Pa] */
  double xv; /* spool position [m] */
  double pa; /* chamber A pressure [Pa] (four-way rig) */
  double pb; /* chamber B pressure [Pa] (four-way rig) */
} hydtune_measurement;

/* u: spool command [m], saturated at the spool limit (and rate-limited if configured), to be
 * held until the next sample; faults: HYDTUNE_FAULT_* bits, 0 when the law ran normally. */
typedef struct {
  double u;
  unsigned faults;
} hydtune_command;

/* Fault bits (the same as hydtune::deploy::Fault). On any fault the command is the safe one
 * (hydtune_runtime_safe_command) and the law's state is not advanced. */
#define HYDTUNE_FAULT_NONE 0u
#define HYDTUNE_FAULT_NONFINITE (1u << 0)       /* NaN/inf measurement, reference, set-point */
#define HYDTUNE_FAULT_OUT_OF_RANGE (1u << 1)    /* x outside the stroke, a pressure implausible */
#define HYDTUNE_FAULT_BAD_COMMAND (1u << 2)     /* the law returned a non-finite command */
#define HYDTUNE_FAULT_POSITION_JUMP (1u << 3)   /* x jumped further than the actuator can move */
#define HYDTUNE_FAULT_FROZEN_POSITION (1u << 4) /* x frozen while the spool is open (latched) */
#define HYDTUNE_FAULT_SUPPLY_LOSS (1u << 5)     /* p_s below a fraction of the model's supply */
#define HYDTUNE_FAULT_MISSING_CHANNEL (1u << 6) /* pc for a four-way law, or pa/pb for 3-way */
/* Only from this ABI: the runtime handle was NULL (u is NaN then: nothing to command). */
#define HYDTUNE_FAULT_NO_RUNTIME (1u << 31)

/* Options of the runtime (hydtune::deploy::RuntimeOptions); fill with
 * hydtune_runtime_options_default, then change what you need. */
typedef struct {
  double rate_limit;          /* |du/dt| bound [m/s]; 0 = none */
  double prefilter_bandwidth; /* step_setpoint's prefilter (w/(s+w))^order: w [rad/s] > 0 */
  int prefilter_order;        /* 6..12 */
  double max_position_step;   /* [m]; < 0: 1.25 v_max T; 0: check off */
  int frozen_samples;         /* samples of identical x with the spool open; 0: check off */
  double frozen_spool_open;   /* [m]; < 0: 2 % of the spool limit */
  double min_supply_fraction; /* 0 <= f < 1; 0: check off */
} hydtune_runtime_options;

HYDTUNE_API hydtune_runtime_options hydtune_runtime_options_default(void);

/* Loads controller_file; use: "controller" (the tuned law) or "pd_baseline" (NULL means
 * "controller"). On failure returns NULL and writes a message naming the file and key into
 * error (at most error_size bytes, NUL-terminated; error may be NULL). */
HYDTUNE_API hydtune_runtime* hydtune_runtime_load(const char* controller_file, const char* use,
                                                  char* error, size_t error_size);
/* As hydtune_runtime_load, with options (NULL: the defaults). */
HYDTUNE_API hydtune_runtime* hydtune_runtime_load_with_options(
    const char* controller_file, const char* use, const hydtune_runtime_options* options,
    char* error, size_t error_size);
HYDTUNE_API void hydtune_runtime_free(hydtune_runtime* runtime); /* NULL is a no-op */

/* Bumpless start from the measured state (prefilter at rest at m->x, rate limiter at m->xv);
 * a NULL, NaN or out-of-range measurement is hydtune_runtime_reset. */
HYDTUNE_API void hydtune_runtime_start(hydtune_runtime* runtime, const hydtune_measurement* m);
/* Start from the safe command: law reset, prefilter primed by the first finite set-point. */
HYDTUNE_API void hydtune_runtime_reset(hydtune_runtime* runtime);

/* One sample at time t [s]; reference: x^d [m] (absolute length) and its derivatives 1..5
 * [m/s^k]. A NULL measurement or reference is a non-finite one (HYDTUNE_FAULT_NONFINITE).
 * Pass the sample's real time: after a late wake-up (periods skipped) the law predicts over the
 * interval since the previous call's t (up to 50 periods), not over one period. */
HYDTUNE_API hydtune_command hydtune_runtime_step(hydtune_runtime* runtime, double t,
                                                 const hydtune_measurement* m,
                                                 const double reference[6]);
/* One sample from a set-point [m] (absolute length, held until the next sample) through the
 * runtime's smooth prefilter. */
HYDTUNE_API hydtune_command hydtune_runtime_step_setpoint(hydtune_runtime* runtime, double t,
                                                          const hydtune_measurement* m,
                                                          double setpoint);

HYDTUNE_API double hydtune_runtime_sample_period(const hydtune_runtime* runtime); /* [s] */
/* The command on a fault [m]: the controller file's "safe_state" (the spool null by default). */
HYDTUNE_API double hydtune_runtime_safe_command(const hydtune_runtime* runtime);
/* The spool null [m]: the open-loop position that holds the load at rest under the model's
 * static pressure (on a rig it drifts). The safe command is this unless the controller file's
 * "safe_state" is {"mode": "spool", "spool": ...}, a fail-safe spool command. */
HYDTUNE_API double hydtune_runtime_null_command(const hydtune_runtime* runtime);
/* 3: a three-way rig (needs pc), 4: a four-way rig (needs pa and pb); 0 for NULL. */
HYDTUNE_API int hydtune_runtime_configuration(const hydtune_runtime* runtime);
/* The reference the latest step_setpoint passed to the law: x^d [m] and derivatives 1..5. */
HYDTUNE_API void hydtune_runtime_last_reference(const hydtune_runtime* runtime, double out[6]);

/* The valve's electrical side, from the controller file's "valve_signal" (the plant's
 * valve.rated_signal and valve.rated_opening): the command u [m] in the valve's signal units,
 * u / rated_opening * rated_signal in A or V (SI: 0.04 for 40 mA, 10 for 10 V), clamped at the
 * spool limit's signal (+-rated_signal when the spool limit is the rated opening). NaN when the
 * file has no "valve_signal", or for a NULL handle. For c.u of a step, every sample. */
HYDTUNE_API double hydtune_runtime_command_signal(const hydtune_runtime* runtime, double u);
/* "A" (a current) or "V" (a voltage): what command_signal returns; "" when the file has no
 * "valve_signal", or for a NULL handle. A static string. */
HYDTUNE_API const char* hydtune_runtime_signal_unit(const hydtune_runtime* runtime);
/* The rated signal [A or V] and the spool opening at it [m]; 0 when not given, NaN for NULL. */
HYDTUNE_API double hydtune_runtime_rated_signal(const hydtune_runtime* runtime);
HYDTUNE_API double hydtune_runtime_rated_opening(const hydtune_runtime* runtime);

/* "nonfinite,out_of_range,...": the names of the bits in faults, into buffer (NUL-terminated,
 * truncated to size); returns the full length. */
HYDTUNE_API size_t hydtune_fault_names(unsigned faults, char* buffer, size_t size);

/* The library's version, "MAJOR.MINOR.PATCH". */
HYDTUNE_API const char* hydtune_version(void);

#ifdef __cplusplus
}
#endif

#endif /* HYDTUNE_RUNTIME_H */
