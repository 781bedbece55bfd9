/* The C ABI under abuse (M10 rows 3–8), run under valgrind and the sanitizers by
 * core/capi/tests/c_example.rs. Prints "ok <row>" per check; exits 1 at the first failure. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "zerodrive.h"

#define CHECK(row, cond)                                         \
  do {                                                           \
    if (!(cond)) {                                               \
      fprintf(stderr, "FAILED row %d: %s\n", row, #cond);        \
      return 1;                                                  \
    }                                                            \
    printf("ok %d %s\n", row, #cond);                            \
  } while (0)

static void *planner_memory(unsigned char fill) {
  size_t align = zd_planner_align(), size = zd_planner_size();
  size = (size + align - 1) / align * align;
  void *m = aligned_alloc(align, size);
  if (m != NULL) memset(m, fill, size);
  return m;
}

static void one_car(ZdObservation *o) {
  memset(o, 0, sizeof *o);
  o->ego_x = 0.0f;
  o->ego_v = 22.0f;
  o->ego_half_lane = 2;
  o->v_set = 25.0f;
  o->t_set = 1.5f;
  o->count = 1;
  o->vehicles[0].id = 7;
  o->vehicles[0].x = 40.0f;
  o->vehicles[0].y = 1.0f;
  o->vehicles[0].vx = 20.0f;
}

/* Row 5: a clock callback that calls back into the planner it is timing. */
struct reentry {
  ZdPlanner *planner;
  void *memory;
  size_t size;
  ZdStatus decide, observe, init;
  uint64_t t;
};

static uint64_t reentrant_clock(void *context) {
  struct reentry *r = context;
  ZdDecision d;
  ZdObservation o;
  ZdPlanner *again = NULL;
  one_car(&o);
  r->decide = zd_decide(r->planner, 5, 0, NULL, NULL, &d);
  r->observe = zd_observe(r->planner, &o);
  r->init = zd_planner_init(r->memory, r->size, 1, 3, &again);
  return ++r->t;
}

int main(void) {
  /* Row 3: any integer is a safe status code. */
  CHECK(3, strcmp(zd_status_message(100), "unknown status code") == 0);
  CHECK(3, strcmp(zd_status_message(-1), "unknown status code") == 0);
  CHECK(3, strcmp(zd_status_message(13), "unknown status code") == 0);
  CHECK(3, strcmp(zd_status_message(ZD_STATUS_BUSY), "unknown status code") != 0);

  size_t size = (zd_planner_size() + zd_planner_align() - 1) / zd_planner_align() * zd_planner_align();

  /* Row 7: a handle to memory that never held a planner is refused, whatever it holds. */
  void *garbage = planner_memory(0x5a);
  ZdObservation o;
  one_car(&o);
  CHECK(7, zd_observe((ZdPlanner *)garbage, &o) == ZD_STATUS_NOT_INITIALISED);
  free(garbage);

  /* Row 4: in the exit case, an ego past the exit is terminal (an observation has no flag). */
  {
    void *m = planner_memory(0);
    ZdPlanner *p = NULL;
    ZdDecision d;
    ZdObservation past;
    one_car(&past);
    past.ego_x = 1001.0f;
    past.vehicles[0].x = 1040.0f;
    CHECK(4, zd_planner_init(m, size, 1, 5, &p) == ZD_STATUS_OK);
    CHECK(4, zd_observe(p, &past) == ZD_STATUS_OK);
    CHECK(4, zd_decide(p, 10, 0, NULL, NULL, &d) == ZD_STATUS_TERMINAL_STATE);
    ZdObservation next = o;
    next.sequence = 1;
    CHECK(4, zd_observe(p, &next) == ZD_STATUS_OK && zd_decide(p, 10, 0, NULL, NULL, &d) == ZD_STATUS_OK);
    /* Time-stamped frames: a repeated or backwards frame is refused, a gap accepted. */
    CHECK(2, zd_observe(p, &next) == ZD_STATUS_STALE_OBSERVATION);
    next.sequence = 0;
    CHECK(2, zd_observe(p, &next) == ZD_STATUS_STALE_OBSERVATION);
    next.sequence = 5;
    CHECK(2, zd_observe(p, &next) == ZD_STATUS_OK);
    free(m);
  }

  /* Row 6: decisions are fully written, so equal decisions compare equal byte for byte. */
  void *ma = planner_memory(0), *mb = planner_memory(0);
  ZdPlanner *a = NULL, *b = NULL;
  CHECK(6, zd_planner_init(ma, size, 1, 11, &a) == ZD_STATUS_OK);
  CHECK(6, zd_planner_init(mb, size, 1, 11, &b) == ZD_STATUS_OK);
  ZdDecision da, db;
  memset(&da, 0xaa, sizeof da);
  memset(&db, 0x55, sizeof db);
  CHECK(6, zd_observe(a, &o) == ZD_STATUS_OK && zd_observe(b, &o) == ZD_STATUS_OK);
  CHECK(6, zd_decide(a, 50, 0, NULL, NULL, &da) == ZD_STATUS_OK);
  CHECK(6, zd_decide(b, 50, 0, NULL, NULL, &db) == ZD_STATUS_OK);
  CHECK(6, memcmp(&da, &db, sizeof da) == 0);

  /* Row 5: re-entering from the clock callback is refused with BUSY and corrupts nothing. */
  struct reentry r = {a, ma, size, ZD_STATUS_OK, ZD_STATUS_OK, ZD_STATUS_OK, 0};
  ZdDecision d;
  CHECK(5, zd_decide(a, 40, UINT64_MAX, reentrant_clock, &r, &d) == ZD_STATUS_OK);
  CHECK(5, r.decide == ZD_STATUS_BUSY && r.observe == ZD_STATUS_BUSY && r.init == ZD_STATUS_BUSY);
  CHECK(5, d.iterations == 40 && d.visits[0] + d.visits[1] + d.visits[2] + d.visits[3] + d.visits[4] == 40);
  CHECK(5, zd_decide(a, 10, 0, NULL, NULL, &d) == ZD_STATUS_OK && d.iterations == 10);
  free(ma);
  free(mb);

  /* Row 16: the model preset: an unknown one is refused, the authors' one decides. */
  {
    void *m = planner_memory(0);
    ZdPlanner *p = NULL;
    ZdDecision d9;
    CHECK(16, zd_planner_init(m, size, 1, 7, &p) == ZD_STATUS_OK);
    CHECK(16, zd_planner_set_model(p, 2, 7) == ZD_STATUS_INVALID_INPUT);
    CHECK(16, zd_planner_set_model(NULL, 1, 7) == ZD_STATUS_NULL_POINTER);
    CHECK(16, zd_planner_set_model(p, 1, 7) == ZD_STATUS_OK);
    CHECK(16, zd_observe(p, &o) == ZD_STATUS_OK);
    CHECK(16, zd_decide(p, 20, 0, NULL, NULL, &d9) == ZD_STATUS_OK && d9.iterations == 20);
    free(m);
  }

  /* Row 8: a released static planner's handle is refused until it is initialised again. */
  ZdPlanner *s = NULL;
  CHECK(8, zd_planner_init_static(1, 1, &s) == ZD_STATUS_OK);
  CHECK(8, zd_observe(s, &o) == ZD_STATUS_OK);
  CHECK(8, zd_planner_release_static() == ZD_STATUS_OK);
  CHECK(8, zd_observe(s, &o) == ZD_STATUS_NOT_INITIALISED);
  CHECK(8, zd_decide(s, 5, 0, NULL, NULL, &d) == ZD_STATUS_NOT_INITIALISED);
  ZdPlanner *s2 = NULL;
  CHECK(8, zd_planner_init_static(1, 2, &s2) == ZD_STATUS_OK);
  CHECK(8, zd_planner_init_static(1, 2, &s2) == ZD_STATUS_ALREADY_INITIALISED);
  CHECK(8, zd_decide(s2, 5, 0, NULL, NULL, &d) == ZD_STATUS_NO_OBSERVATION);
  CHECK(8, s2 != s && zd_observe(s, &o) == ZD_STATUS_NOT_INITIALISED); /* two owners: no */
  CHECK(8, zd_observe(s2, &o) == ZD_STATUS_OK);
  CHECK(8, zd_planner_release_static() == ZD_STATUS_OK);
  return 0;
}
