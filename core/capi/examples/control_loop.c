/* A control loop in C on the zerodrive planner: replays a log of observations (one per line,
 * written by the capi tests from a simulated drive), feeds each to the planner, decides with an
 * iteration budget and a deadline on a monotonic clock, and prints one line per step:
 * "<step> <action> <iterations> <status>".
 *
 * Log line: ego_x ego_v ego_half_lane ego_lane_change v_set t_set count, then per vehicle
 * id x y vx vy.
 *
 * Usage: control_loop <log> <case: 0 continuous, 1 exit> <iterations> [--static]
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "zerodrive.h"

static uint64_t monotonic_us(void *context) {
  (void)context;
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static int read_observation(FILE *f, ZdObservation *o) {
  int half_lane, lane_change;
  unsigned count;
  memset(o, 0, sizeof *o);
  if (fscanf(f, "%f %f %d %d %f %f %u", &o->ego_x, &o->ego_v, &half_lane, &lane_change,
             &o->v_set, &o->t_set, &count) != 7) {
    return 0;
  }
  if (count > 20 || half_lane < 0 || half_lane > 255 || lane_change < -1 || lane_change > 1) {
    return -1;
  }
  o->ego_half_lane = (uint8_t)half_lane;
  o->ego_lane_change = (int8_t)lane_change;
  o->count = count;
  for (unsigned k = 0; k < count; k++) {
    ZdVehicle *v = &o->vehicles[k];
    if (fscanf(f, "%u %f %f %f %f", &v->id, &v->x, &v->y, &v->vx, &v->vy) != 5) {
      return -1;
    }
  }
  return 1;
}

int main(int argc, char **argv) {
  if (argc < 4) {
    fprintf(stderr, "usage: %s <log> <case> <iterations> [--static]\n", argv[0]);
    return 2;
  }
  FILE *log = fopen(argv[1], "r");
  if (!log) {
    perror(argv[1]);
    return 2;
  }
  uint8_t which = (uint8_t)atoi(argv[2]);
  uint32_t iterations = (uint32_t)strtoul(argv[3], NULL, 10);
  int use_static = argc > 4 && strcmp(argv[4], "--static") == 0;

  void *memory = NULL;
  ZdPlanner *planner = NULL;
  ZdStatus s;
  if (use_static) {
    s = zd_planner_init_static(which, 1, &planner);
  } else {
    size_t align = zd_planner_align(), size = zd_planner_size();
    size = (size + align - 1) / align * align;
    memory = aligned_alloc(align, size);
    /* zd_planner_init reads the first word to refuse re-initialising a planner in use: zeroed
       memory keeps memory checkers from reporting that read of uninitialised bytes. */
    if (memory != NULL) memset(memory, 0, size);
    s = zd_planner_init(memory, size, which, 1, &planner);
  }
  if (s != ZD_STATUS_OK) {
    fprintf(stderr, "init: %s\n", zd_status_message(s));
    free(memory);
    return 1;
  }
  /* Bad input gets a status, never a crash. */
  if (zd_observe(planner, NULL) != ZD_STATUS_NULL_POINTER ||
      zd_decide(planner, 10, 0, NULL, NULL, NULL) != ZD_STATUS_NULL_POINTER) {
    fprintf(stderr, "null checks failed\n");
    return 1;
  }

  ZdObservation obs;
  ZdDecision d;
  int step = 0, r;
  while ((r = read_observation(log, &obs)) == 1) {
    obs.sequence = (uint32_t)step; /* one frame per step: the planner refuses repeats */
    s = zd_observe(planner, &obs);
    if (s == ZD_STATUS_OK) {
      /* Deadline: 0.75 s from now, far more than the budget needs. */
      uint64_t deadline = monotonic_us(NULL) + 750000u;
      s = zd_decide(planner, iterations, deadline, monotonic_us, NULL, &d);
    }
    if (s == ZD_STATUS_OK) {
      printf("%d %u %u ok\n", step, (unsigned)d.action, (unsigned)d.iterations);
    } else {
      printf("%d - 0 %s\n", step, zd_status_message(s));
    }
    step++;
  }
  fclose(log);
  if (use_static && zd_planner_release_static() != ZD_STATUS_OK) {
    fprintf(stderr, "release failed\n");
    return 1;
  }
  free(memory);
  if (r < 0) {
    fprintf(stderr, "malformed log line at step %d\n", step);
    return 1;
  }
  return 0;
}
