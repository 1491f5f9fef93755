/* A real-time control loop on hydtune's C ABI (hydtune_runtime.h), as a rig program runs it.
 *
 *   hydtune_rt_loop [CONTROLLER.json] [--seconds S] [--fifo PRIO] [--mlockall]
 *                   [--max-misses N] [--csv FILE] [--lockstep]
 *
 * A periodic thread at the controller's rate (1 / hydtune_runtime_sample_period) wakes on an
 * absolute CLOCK_MONOTONIC deadline (clock_nanosleep TIMER_ABSTIME: no drift, no accumulated
 * sleep error), reads the measurement, steps the runtime with a set-point, writes the command.
 * Optionally SCHED_FIFO at PRIO (needs CAP_SYS_NICE or root) and mlockall (no page faults in
 * the loop). The watchdog: a cycle whose command is written after the next wake-up time has
 * missed its deadline; N misses in a row (--max-misses, default 5; 0 = never) command the safe
 * spool and stop the loop (exit 4). After a late wake-up the loop skips the periods it lost
 * instead of running them back to back; the simulated rig runs through them under the command
 * it holds, as a real one would. --lockstep keeps the simulated rig and the runtime's t one
 * period per cycle whatever the wake-up (the wall-clock schedule still skips): the closed loop is then the same on a
 * loaded machine as on an idle one, while late wake-ups are still measured and counted (the
 * CTest runs so; a stall of the loop on a shared machine is not a property of the program).
 *
 * The rig sits behind two functions, rig_read (measurement source) and rig_write (command sink):
 * by default a simulated three-way rig (the paper's plant, RK4 at 4 sub-steps per sample);
 * replace the two for a real one (an EtherCAT, analogue or fieldbus read and write).
 *
 * At the end it prints, as cyclictest does, the wake-up latency (actual wake-up minus the
 * deadline) and the step time (hydtune_runtime_step_setpoint alone): min, p50, p99, p99.9, max
 * and a histogram. Exit 0: ran to the end with the load settled within 1 mm of each set-point
 * (over the last 0.2 s of each); 2: bad input; 3: the runtime reported faults; 4: the watchdog
 * tripped; 5: the load did not settle. */
#define _GNU_SOURCE
#include <hydtune/hydtune_runtime.h>

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

/* ---- The simulated rig: three-way valve-controlled cylinder (models/paper_rig.json). ---- */
typedef struct {
  double x, v, pc, xv, xvd; /* length [m], velocity, control pressure [Pa], spool [m], rate */
  double u;                 /* the command held over the sample [m] */
  double t;                 /* rig time [s] */
} rig_state;

static const double kA = 11.4e-4, ka = 6.33e-4, kL = 1.37, kPs = 1500 * 6894.757293168361;
static const double kBeta = 700e6, kC = 1.5e-4, kUnder = 55.4e-6, kM = 30.0, kG = 9.81;
static const double kPl = 1e4, kWv = 255.0, kZv = 0.6, kUmax = 5e-3, kVisc = 1000.0;

/* Orifice flow through an edge of opening a [m] at pressure drop dp [Pa], laminar near 0. */
static double edge_flow(double a, double dp) {
  if (a <= 0.0) return 0.0;
  return kC * a * dp / pow(dp * dp + kPl * kPl, 0.25);
}

static void rig_derivatives(const double* s, double u, double* d) {
  const double x = s[0], v = s[1], pc = s[2], xv = s[3], xvd = s[4];
  const double q = edge_flow(xv + kUnder, kPs - pc) - edge_flow(kUnder - xv, pc);
  const double us = u > kUmax ? kUmax : u < -kUmax ? -kUmax : u;
  d[0] = v;
  d[1] = (pc * kA - kPs * ka - kVisc * v + kM * kG) / kM;
  d[2] = kBeta / (kA * (x - kL)) * (q - kA * v);
  d[3] = xvd;
  d[4] = kWv * kWv * (us - xv) - 2.0 * kZv * kWv * xvd;
}

static void rig_advance(rig_state* r, double dt) {
  double s[5] = {r->x, r->v, r->pc, r->xv, r->xvd}, k[4][5], y[5];
  const int n = 4;
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    rig_derivatives(s, r->u, k[0]);
    for (int j = 0; j < 5; ++j) y[j] = s[j] + 0.5 * h * k[0][j];
    rig_derivatives(y, r->u, k[1]);
    for (int j = 0; j < 5; ++j) y[j] = s[j] + 0.5 * h * k[1][j];
    rig_derivatives(y, r->u, k[2]);
    for (int j = 0; j < 5; ++j) y[j] = s[j] + h * k[2][j];
    rig_derivatives(y, r->u, k[3]);
    for (int j = 0; j < 5; ++j) s[j] += h / 6.0 * (k[0][j] + 2 * k[1][j] + 2 * k[2][j] + k[3][j]);
  }
  r->x = s[0], r->v = s[1], r->pc = s[2], r->xv = s[3], r->xvd = s[4];
  r->t += dt;
}

/* At rest at extension ext: the static pressure balances gravity, the spool at its null. */
static void rig_init(rig_state* r, double ext) {
  memset(r, 0, sizeof *r);
  r->x = kL + ext;
  r->pc = (kPs * ka - kM * kG) / kA;
}

/* The measurement source: the sensors' view of the rig (here exact). Returns 0 on success. */
static int rig_read(void* ctx, hydtune_measurement* m) {
  const rig_state* r = ctx;
  m->x = r->x;
  m->pc = r->pc;
  m->ps = kPs;
  m->xv = r->xv;
  m->pa = NAN;
  m->pb = NAN;
  return 0;
}

/* The command sink: the spool command [m], held until the next sample. The simulated rig
 * advances one sample under it (inside the loop's period, outside the step time). */
static void rig_write(void* ctx, double u, double dt) {
  rig_state* r = ctx;
  r->u = u;
  rig_advance(r, dt);
}

/* ---- The loop. ---- */
typedef struct {
  const char* controller;
  double seconds;
  int fifo, lock, max_misses, lockstep;
  const char* csv;
} options;

typedef struct {
  hydtune_runtime* rt;
  options o;
  long n, misses, worst_run, faulted;
  int tripped;
  double max_error; /* |x - set-point| over the last 0.2 s of each set-point [m] */
  long* wake_ns;    /* per cycle: wake-up latency [ns] */
  long* step_ns;    /* per cycle: step time [ns] */
} loop;

static long ns_between(const struct timespec* a, const struct timespec* b) {
  return (b->tv_sec - a->tv_sec) * 1000000000L + (b->tv_nsec - a->tv_nsec);
}

static void add_ns(struct timespec* t, long ns) {
  t->tv_nsec += ns;
  while (t->tv_nsec >= 1000000000L) {
    t->tv_nsec -= 1000000000L;
    ++t->tv_sec;
  }
}

/* A square wave of set-points: 0.10 m and 0.15 m extension, 1 s each. */
static double setpoint_at(double t) { return kL + (((long)floor(t)) % 2 ? 0.15 : 0.10); }

static void* loop_thread(void* arg) {
  loop* l = arg;
  rig_state rig;
  hydtune_measurement m;
  struct timespec next, now, t0, t1;
  const double dt = hydtune_runtime_sample_period(l->rt);
  const long period = (long)llround(dt * 1e9);
  const long cycles = (long)llround(l->o.seconds / dt);
  long run = 0;
  FILE* csv = l->o.csv ? fopen(l->o.csv, "w") : NULL;
  /* A SCHED_OTHER thread's sleeps end up to 50 us late by default (timer slack): 1 ns. */
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (csv) fprintf(csv, "t,setpoint,x,u,faults,wake_ns,step_ns\n");
  rig_init(&rig, 0.10);
  rig_read(&rig, &m);
  hydtune_runtime_start(l->rt, &m);
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (long k = 0; k < cycles; ++k) {
    add_ns(&next, period);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
    }
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double t = k * dt, sp = setpoint_at(t);
    rig_read(&rig, &m);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    const hydtune_command c = hydtune_runtime_step_setpoint(l->rt, t, &m, sp);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    rig_write(&rig, c.u, dt);
    l->wake_ns[l->n] = ns_between(&next, &now);
    l->step_ns[l->n] = ns_between(&t0, &t1);
    ++l->n;
    if (c.faults) ++l->faulted;
    if (fmod(t, 1.0) > 0.8 && fabs(m.x - sp) > l->max_error) l->max_error = fabs(m.x - sp);
    if (csv)
      fprintf(csv, "%.6f,%.9g,%.9g,%.9g,%u,%ld,%ld\n", t, sp, m.x, c.u, c.faults,
              l->wake_ns[l->n - 1], l->step_ns[l->n - 1]);
    /* The watchdog: the command went out after the next deadline. */
    struct timespec deadline = next;
    add_ns(&deadline, period);
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (ns_between(&deadline, &now) > 0) {
      ++l->misses;
      if (++run > l->worst_run) l->worst_run = run;
      if (l->o.max_misses > 0 && run >= l->o.max_misses) {
        rig_write(&rig, hydtune_runtime_safe_command(l->rt), dt);
        l->tripped = 1;
        break;
      }
      /* Skip the periods already lost: the next wake-up is in the future. The rig does not
       * wait for a late controller: it moves on under the command it holds. */
      while (ns_between(&next, &now) > period) {
        add_ns(&next, period);
        if (l->o.lockstep) continue; /* the wall clock skips; t and the rig do not */
        ++k;
        rig_advance(&rig, dt);
      }
    } else {
      run = 0;
    }
  }
  if (csv) fclose(csv);
  return NULL;
}

static int cmp_long(const void* a, const void* b) {
  const long x = *(const long*)a, y = *(const long*)b;
  return (x > y) - (x < y);
}

/* Percentiles and a histogram (bucket width [ns], up to 40 buckets, the last one open). */
static void report(const char* what, long* v, long n, long bucket) {
  if (n == 0) return;
  qsort(v, n, sizeof *v, cmp_long);
  const double q[] = {0.5, 0.99, 0.999};
  printf("%s [us]: min %.2f  p50 %.2f  p99 %.2f  p99.9 %.2f  max %.2f  (%ld samples)\n", what,
         v[0] / 1e3, v[(long)(q[0] * (n - 1))] / 1e3, v[(long)(q[1] * (n - 1))] / 1e3,
         v[(long)(q[2] * (n - 1))] / 1e3, v[n - 1] / 1e3, n);
  long counts[40] = {0};
  for (long i = 0; i < n; ++i) {
    long b = v[i] < 0 ? 0 : v[i] / bucket;
    counts[b > 39 ? 39 : b]++;
  }
  for (int b = 0; b < 40; ++b)
    if (counts[b])
      printf("  %s%7.2f us %8ld\n", b == 39 ? ">=" : "  ", b * bucket / 1e3, counts[b]);
}

static int parse(int argc, char** argv, options* o) {
  o->controller = NULL;
  o->seconds = 10.0;
  o->fifo = 0, o->lock = 0, o->max_misses = 5, o->lockstep = 0;
  o->csv = NULL;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const int more = i + 1 < argc;
    if (!strcmp(a, "--seconds") && more) o->seconds = atof(argv[++i]);
    else if (!strcmp(a, "--fifo") && more) o->fifo = atoi(argv[++i]);
    else if (!strcmp(a, "--mlockall")) o->lock = 1;
    else if (!strcmp(a, "--lockstep")) o->lockstep = 1;
    else if (!strcmp(a, "--max-misses") && more) o->max_misses = atoi(argv[++i]);
    else if (!strcmp(a, "--csv") && more) o->csv = argv[++i];
    else if (a[0] != '-' && !o->controller) o->controller = a;
    else return -1;
  }
  if (!o->controller || !(o->seconds > 0.0) || o->fifo < 0 || o->fifo > 99) return -1;
  return 0;
}

static int start_thread(loop* l, pthread_t* th) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  if (l->o.fifo > 0) {
    struct sched_param sp = {.sched_priority = l->o.fifo};
    pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
    pthread_attr_setschedparam(&attr, &sp);
  }
  int e = pthread_create(th, &attr, loop_thread, l);
  if (e == EPERM && l->o.fifo > 0) {
    fprintf(stderr, "rt_loop: SCHED_FIFO %d not permitted (CAP_SYS_NICE): running SCHED_OTHER\n",
            l->o.fifo);
    pthread_attr_setinheritsched(&attr, PTHREAD_INHERIT_SCHED);
    e = pthread_create(th, &attr, loop_thread, l);
  }
  pthread_attr_destroy(&attr);
  return e;
}

int main(int argc, char** argv) {
  loop l;
  char error[512];
  pthread_t th;
  memset(&l, 0, sizeof l);
  if (parse(argc, argv, &l.o) != 0) {
    fprintf(stderr, "usage: %s CONTROLLER.json [--seconds S] [--fifo PRIO] [--mlockall] "
                    "[--max-misses N] [--csv FILE] [--lockstep]\n", argv[0]);
    return 2;
  }
  l.rt = hydtune_runtime_load(l.o.controller, "controller", error, sizeof error);
  if (!l.rt) {
    fprintf(stderr, "rt_loop: %s\n", error);
    return 2;
  }
  if (hydtune_runtime_configuration(l.rt) != 3) {
    fprintf(stderr, "rt_loop: %s: the simulated rig is three-way; the file's law is four-way\n",
            l.o.controller);
    return 2;
  }
  const double dt = hydtune_runtime_sample_period(l.rt);
  const long cycles = (long)llround(l.o.seconds / dt) + 1;
  l.wake_ns = calloc(cycles, sizeof(long));
  l.step_ns = calloc(cycles, sizeof(long));
  if (!l.wake_ns || !l.step_ns) return 1;
  /* Lock after the buffers are touched, so the loop takes no page fault. */
  if (l.o.lock && mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    fprintf(stderr, "rt_loop: mlockall: %s (continuing)\n", strerror(errno));
  printf("hydtune %s: %s at %.0f Hz for %.1f s%s%s\n", hydtune_version(), l.o.controller,
         1.0 / dt, l.o.seconds, l.o.fifo ? ", SCHED_FIFO" : "", l.o.lock ? ", mlockall" : "");
  if (start_thread(&l, &th) != 0 || pthread_join(th, NULL) != 0) {
    fprintf(stderr, "rt_loop: cannot start the loop thread\n");
    return 1;
  }
  printf("cycles %ld, deadline misses %ld (longest run %ld), faulted samples %ld, "
         "settled error %.3g mm%s\n", l.n, l.misses, l.worst_run, l.faulted,
         1e3 * l.max_error, l.tripped ? ", WATCHDOG TRIPPED: safe command" : "");
  report("wake-up latency", l.wake_ns, l.n, 10000);
  report("step time", l.step_ns, l.n, 250);
  hydtune_runtime_free(l.rt);
  free(l.wake_ns);
  free(l.step_ns);
  if (l.tripped) return 4;
  if (l.faulted) return 3;
  return l.max_error > 1e-3 ? 5 : 0;
}
