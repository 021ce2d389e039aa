/*
 * Rejected arguments of the joint-law API, and the custom allocator.
 *
 * For every rejection: the status; that err.message names the argument and
 * its value (so that a user can tell which of many fields is wrong); and
 * that nothing was changed (the out pointer and the output buffers keep a
 * sentinel). Then an allocator that counts: every allocation of a law is
 * freed on destroy, with the size that was asked for, and a failing
 * allocator leaks nothing and leaves *out alone.
 */
#include "test_helpers.h"

/* ------------------------------------------------------------------------ */
/* Helpers                                                                   */
/* ------------------------------------------------------------------------ */

static int sentinel_object;
#define SENTINEL_LAW ((tubedem_joint_law *)(void *)&sentinel_object)

/* Create must fail with `want`, leave *out alone, and name every one of the
 * (up to three) strings in its message. */
static void expect_create_fails(const tubedem_joint_law_type *type, const void *params,
                                tubedem_status want, const char *s1, const char *s2,
                                const char *s3)
{
  tubedem_joint_law *law = SENTINEL_LAW;
  tubedem_error err;
  memset(&err, 0, sizeof err);
  tubedem_status s = tubedem_joint_law_create(type, params, NULL, &law, &err);
  if (s != want)
    fail_msg("create(%s) returned %d (%s), expected %d; message '%s'",
             type && type->name ? type->name : "?", (int)s, tubedem_status_string(s), (int)want,
             err.message);
  assert_ptr_equal(law, SENTINEL_LAW);
  assert_int_equal(err.status, want);
  const char *subs[3] = {s1, s2, s3};
  for (int i = 0; i < 3; i++)
    if (subs[i] && !strstr(err.message, subs[i]))
      fail_msg("message '%s' does not name '%s'", err.message, subs[i]);
}

static void expect_create_ok(const tubedem_joint_law_type *type, const void *params)
{
  tubedem_joint_law *law = NULL;
  tubedem_error err;
  tubedem_status s = tubedem_joint_law_create(type, params, NULL, &law, &err);
  if (s != TUBEDEM_OK)
    fail_msg("create(%s) refused valid params: %s", type->name, err.message);
  assert_int_equal(err.status, TUBEDEM_OK);
  assert_string_equal(err.message, "");
  tubedem_joint_law_destroy(law);
}

/* The def must be refused by the law with E_INVALID naming s1 and s2, and
 * be left as it was. */
static void expect_def_fails(const tubedem_joint_law *law, const tubedem_joint_def *def,
                             const char *s1, const char *s2)
{
  tubedem_joint_def copy = *def;
  tubedem_error err;
  memset(&err, 0, sizeof err);
  tubedem_status s = tubedem_joint_law_check_def(law, def, &err);
  if (s != TUBEDEM_E_INVALID)
    fail_msg("check_def(%s) returned %d, expected E_INVALID; message '%s'",
             tubedem_joint_law_get_name(law), (int)s, err.message);
  assert_int_equal(err.status, TUBEDEM_E_INVALID);
  assert_memory_equal(&copy, def, sizeof copy);
  if (s1 && !strstr(err.message, s1))
    fail_msg("message '%s' does not name '%s'", err.message, s1);
  if (s2 && !strstr(err.message, s2))
    fail_msg("message '%s' does not name '%s'", err.message, s2);
}

static const tubedem_joint_law_type *builtin(int i)
{
  switch (i) {
  case 0: return tubedem_joint_law_type_linear();
  case 1: return tubedem_joint_law_type_ovalisation();
  case 2: return tubedem_joint_law_type_buckling();
  default: return tubedem_joint_law_type_combined();
  }
}
static int reads_oval(int i) { return i == 1 || i == 3; }
static int reads_buckling(int i) { return i == 2 || i == 3; }

/* ------------------------------------------------------------------------ */
/* Parameters                                                                */
/* ------------------------------------------------------------------------ */

typedef struct bad_param {
  const char *field; /* named in the message */
  const char *value; /* as printed with %g */
  int oval, buck;    /* only laws that read the field refuse it */
  void (*apply)(tubedem_bending_params *p);
} bad_param;

static void kb_neg(tubedem_bending_params *p) { p->kb = -3; }
static void kb_nan(tubedem_bending_params *p) { p->kb = NAN; }
static void kb_inf(tubedem_bending_params *p) { p->kb = INFINITY; }
static void cb_neg(tubedem_bending_params *p) { p->cb = -1.5; }
static void cb_nan(tubedem_bending_params *p) { p->cb = NAN; }
static void pov_neg(tubedem_bending_params *p) { p->p_ov = -2; }
static void pov_inf(tubedem_bending_params *p) { p->p_ov = INFINITY; }
static void thb_neg(tubedem_bending_params *p) { p->theta_b = -0.125; }
static void thb_nan(tubedem_bending_params *p) { p->theta_b = NAN; }
static void b_zero(tubedem_bending_params *p) { p->b = 0; }
static void b_neg(tubedem_bending_params *p) { p->b = -5; }
static void b2_zero(tubedem_bending_params *p) { p->b2 = 0; }
static void b2_neg(tubedem_bending_params *p) { p->b2 = -0.01; }
static void thb2_eq(tubedem_bending_params *p) { p->theta_b = p->theta_b2 = 0.03125; }
static void thb2_lt(tubedem_bending_params *p) { p->theta_b = 0.04; p->theta_b2 = 0.0375; }
static void thb2_inf(tubedem_bending_params *p) { p->theta_b2 = INFINITY; }
static void pivot_bad(tubedem_bending_params *p) { p->pivot = 7; }
static void size_bad(tubedem_bending_params *p) { p->struct_size = 3; }

static const bad_param bad_params[] = {
    {"kb", "-3", 0, 0, kb_neg},
    {"kb", "nan", 0, 0, kb_nan},
    {"kb", "inf", 0, 0, kb_inf},
    {"cb", "-1.5", 0, 0, cb_neg},
    {"cb", "nan", 0, 0, cb_nan},
    {"p_ov", "-2", 1, 0, pov_neg},
    {"p_ov", "inf", 1, 0, pov_inf},
    {"theta_b", "-0.125", 0, 1, thb_neg},
    {"theta_b", "nan", 0, 1, thb_nan},
    {"b = ", "0", 0, 1, b_zero},
    {"b = ", "-5", 0, 1, b_neg},
    {"b2", "0", 0, 1, b2_zero},
    {"b2", "-0.01", 0, 1, b2_neg},
    {"theta_b2", "0.03125", 0, 1, thb2_eq},
    {"theta_b2", "0.0375", 0, 1, thb2_lt},
    {"theta_b2", "inf", 0, 1, thb2_inf},
    {"pivot", "7", 0, 1, pivot_bad},
    {"struct_size", "3", 0, 0, size_bad},
};

static void test_bad_params(void **unused)
{
  (void)unused;
  for (size_t k = 0; k < sizeof bad_params / sizeof bad_params[0]; k++) {
    const bad_param *bp = &bad_params[k];
    for (int li = 0; li < 4; li++) {
      tubedem_bending_params p = th_params_default();
      bp->apply(&p);
      int refused = (!bp->oval && !bp->buck) || (bp->oval && reads_oval(li)) ||
                    (bp->buck && reads_buckling(li));
      if (refused)
        expect_create_fails(builtin(li), &p, TUBEDEM_E_INVALID, bp->field, bp->value, NULL);
      else /* a law ignores the fields it does not read (joint_law.h) */
        expect_create_ok(builtin(li), &p);
    }
  }
  /* the defaults and the edges of the valid ranges are accepted */
  for (int li = 0; li < 4; li++) {
    tubedem_bending_params p = th_params_default();
    expect_create_ok(builtin(li), &p);
    p.kb = p.cb = p.p_ov = p.theta_b = 0;
    p.b = 50; /* keeps b theta_b2 = 1.86 < pi with theta_b = 0 */
    expect_create_ok(builtin(li), &p);
  }
  /* NULL params */
  for (int li = 0; li < 4; li++)
    expect_create_fails(builtin(li), NULL, TUBEDEM_E_INVALID, "params", "NULL", NULL);
  /* the pure functions answer NaN to what they cannot use */
  tubedem_bending_params p = th_params_default();
  tubedem_joint_def def = th_def_tube(8.24e-3, 0.64e-3, 0.2 / 7, 20);
  assert_true(isnan(tubedem_buckling_delta(NULL, &def, 0.05)));
  assert_true(isnan(tubedem_buckling_delta(&p, NULL, 0.05)));
  assert_true(isnan(tubedem_buckling_delta(&p, &def, NAN)));
  assert_true(isnan(tubedem_ovalisation_xi(1.0, NULL, 1e-3)));
}

static void test_bad_init_calls(void **unused)
{
  (void)unused;
  tubedem_bending_params p, sentinel;
  memset(&p, 0x5C, sizeof p);
  sentinel = p;
  assert_int_equal(tubedem_bending_params_init(NULL, sizeof p), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_bending_params_init(&p, sizeof p - 1), TUBEDEM_E_INVALID);
  assert_memory_equal(&p, &sentinel, sizeof p);
  tubedem_joint_def d, dsent;
  memset(&d, 0x5C, sizeof d);
  dsent = d;
  assert_int_equal(tubedem_joint_def_init(NULL, sizeof d), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_def_init(&d, sizeof d - 1), TUBEDEM_E_INVALID);
  assert_memory_equal(&d, &dsent, sizeof d);
}

/* ------------------------------------------------------------------------ */
/* Joint defs                                                                */
/* ------------------------------------------------------------------------ */

static void test_bad_defs(void **unused)
{
  (void)unused;
  tubedem_bending_params p = th_params_default();
  for (int li = 0; li < 4; li++) {
    tubedem_joint_law *law = th_law_make(builtin(li), &p);
    tubedem_joint_def good = th_def_tube(8.24e-3, 0.64e-3, 0.2 / 7, 20), d;

    /* spring counts: linear needs N >= 3 (any N >= 3 is isotropic); the
     * others N a multiple of 4, as the paper's reconfiguration assumes */
    const int bad_linear[] = {-4, 0, 1, 2, 4097};
    const int bad_multiple4[] = {-4, 0, 2, 3, 5, 6, 10, 22, 4100};
    const int ok_linear[] = {3, 4, 5, 7, 20, 4096};
    const int ok_multiple4[] = {4, 8, 12, 20, 4096};
    const int *bad = li == 0 ? bad_linear : bad_multiple4;
    size_t nbad = li == 0 ? sizeof bad_linear / sizeof(int) : sizeof bad_multiple4 / sizeof(int);
    const int *ok = li == 0 ? ok_linear : ok_multiple4;
    size_t nok = li == 0 ? sizeof ok_linear / sizeof(int) : sizeof ok_multiple4 / sizeof(int);
    for (size_t k = 0; k < nbad; k++) {
      d = good;
      d.n_springs = bad[k];
      char val[32];
      snprintf(val, sizeof val, "n_springs = %d", bad[k]);
      expect_def_fails(law, &d, val, NULL);
    }
    for (size_t k = 0; k < nok; k++) {
      d = good;
      d.n_springs = ok[k];
      TH_ASSERT_OK(tubedem_joint_law_check_def(law, &d, NULL));
    }

    /* geometry */
    d = good;
    d.wall = 1.01 * d.outer_radius; /* thicker than a solid rod */
    expect_def_fails(law, &d, "wall = 0.0041612", "outer_radius");
    d.wall = 0.006;
    expect_def_fails(law, &d, "wall = 0.006", NULL);
    d.wall = 0;
    expect_def_fails(law, &d, "wall = 0", NULL);
    d = good;
    d.outer_radius = NAN;
    expect_def_fails(law, &d, "outer_radius", "nan");
    d.outer_radius = -1;
    expect_def_fails(law, &d, "outer_radius", "-1");
    d = good;
    d.segment_length = INFINITY;
    expect_def_fails(law, &d, "segment_length", "inf");
    d.segment_length = 0;
    expect_def_fails(law, &d, "segment_length", "0");
    /* the def's own spring-dampers */
    d = good;
    d.k_trans = -1;
    expect_def_fails(law, &d, "k_trans", "-1");
    d = good;
    d.c_trans = NAN;
    expect_def_fails(law, &d, "c_trans", "nan");
    d = good;
    d.k_twist = -2;
    expect_def_fails(law, &d, "k_twist", "-2");
    d = good;
    d.c_twist = -INFINITY;
    expect_def_fails(law, &d, "c_twist", "inf");
    d = good;
    d.struct_size = 8;
    expect_def_fails(law, &d, "struct_size = 8", NULL);

    tubedem_error err;
    assert_int_equal(tubedem_joint_law_check_def(law, NULL, &err), TUBEDEM_E_INVALID);
    assert_non_null(strstr(err.message, "joint def"));
    assert_int_equal(tubedem_joint_law_check_def(NULL, &good, &err), TUBEDEM_E_INVALID);
    assert_non_null(strstr(err.message, "law"));
    tubedem_joint_law_destroy(law);
  }
  /* a def on its own */
  tubedem_joint_def d = th_def_tube(8.24e-3, 0.64e-3, 0.2 / 7, 20);
  tubedem_error err;
  TH_ASSERT_OK(tubedem_joint_def_check(&d, &err));
  d.wall = 0.01;
  assert_int_equal(tubedem_joint_def_check(&d, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "wall = 0.01"));
  d.wall = 0.5e-3;
  d.n_springs = 0;
  assert_int_equal(tubedem_joint_def_check(&d, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "n_springs = 0"));
  assert_int_equal(tubedem_joint_def_check(NULL, &err), TUBEDEM_E_INVALID);
}

/* ------------------------------------------------------------------------ */
/* User vtables                                                              */
/* ------------------------------------------------------------------------ */

static void test_bad_vtables(void **unused)
{
  (void)unused;
  tubedem_bending_params p = th_params_default();
  const tubedem_joint_law_type *lin = tubedem_joint_law_type_linear();
  const tubedem_joint_law_type *buck = tubedem_joint_law_type_buckling();
  tubedem_joint_law_type t;
  char num[48];

  t = *lin; /* a user's copy of a valid table is accepted */
  expect_create_ok(&t, &p);

  t = *lin;
  t.struct_size = sizeof t - sizeof(void *); /* an older, shorter table */
  snprintf(num, sizeof num, "struct_size = %zu", t.struct_size);
  expect_create_fails(&t, &p, TUBEDEM_E_ABI, num, NULL, NULL);
  t.struct_size = 0;
  expect_create_fails(&t, &p, TUBEDEM_E_ABI, "struct_size = 0", NULL, NULL);

  t = *lin;
  t.abi_version = TUBEDEM_JOINT_LAW_ABI + 1;
  snprintf(num, sizeof num, "abi_version = %u", (unsigned)t.abi_version);
  expect_create_fails(&t, &p, TUBEDEM_E_ABI, num, NULL, NULL);
  t.abi_version = 0;
  expect_create_fails(&t, &p, TUBEDEM_E_ABI, "abi_version = 0", NULL, NULL);

  t = *lin;
  t.check = NULL;
  expect_create_fails(&t, &p, TUBEDEM_E_INVALID, "check is NULL", "linear", NULL);
  t = *lin;
  t.evaluate = NULL;
  expect_create_fails(&t, &p, TUBEDEM_E_INVALID, "evaluate is NULL", "linear", NULL);
  t = *lin;
  t.name = NULL;
  expect_create_fails(&t, &p, TUBEDEM_E_INVALID, "name is NULL", NULL, NULL);
  t = *buck;
  t.init_state = NULL; /* a state nobody can initialise */
  expect_create_fails(&t, &p, TUBEDEM_E_INVALID, "init_state", "state_size", NULL);

  expect_create_fails(NULL, &p, TUBEDEM_E_INVALID, "type", NULL, NULL);
  tubedem_error err;
  assert_int_equal(tubedem_joint_law_create(lin, &p, NULL, NULL, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "out"));
  /* err may be NULL: the status alone still comes back */
  tubedem_joint_law *law = SENTINEL_LAW;
  t = *lin;
  t.abi_version = 99;
  assert_int_equal(tubedem_joint_law_create(&t, &p, NULL, &law, NULL), TUBEDEM_E_ABI);
  assert_ptr_equal(law, SENTINEL_LAW);

  /* optional entries missing: the operations say so */
  t = *lin;
  t.stiffness_bound = NULL;
  t.springs = NULL;
  law = th_law_make(&t, &p);
  tubedem_joint_def def = th_def_tube(8.24e-3, 0.64e-3, 0.2 / 7, 20);
  double k = -7, c = -7, beta[2] = {0.01, 0}, xy[40];
  assert_int_equal(tubedem_joint_law_stiffness_bound(law, &def, &k, &c), TUBEDEM_E_UNSUPPORTED);
  assert_true(k == -7 && c == -7);
  assert_int_equal(tubedem_joint_law_springs(law, &def, NULL, beta, xy), TUBEDEM_E_UNSUPPORTED);
  tubedem_joint_law_destroy(law);
  tubedem_joint_law_destroy(NULL); /* a no-op */

  assert_null(tubedem_joint_law_type_find("no such law"));
  assert_null(tubedem_joint_law_type_find(NULL));
  assert_ptr_equal(tubedem_joint_law_type_find("combined"), tubedem_joint_law_type_combined());
}

/* ------------------------------------------------------------------------ */
/* Kernel and law calls                                                      */
/* ------------------------------------------------------------------------ */

static void test_bad_kernel_calls(void **unused)
{
  (void)unused;
  tubedem_bending_params p = th_params_default();
  tubedem_joint_law *lin = th_law_make(tubedem_joint_law_type_linear(), &p);
  tubedem_joint_law *buck = th_law_make(tubedem_joint_law_type_buckling(), &p);
  tubedem_joint_def def = th_def_tube(8.24e-3, 0.64e-3, 0.2 / 7, 20);
  def.k_trans = 1e6;
  double phi[3] = {0.1, 0.05, 0};
  tubedem_joint_input in;
  th_joint_input_simple(&in, phi);
  tubedem_buckling_state st, st_sent;
  TH_ASSERT_OK(tubedem_joint_law_init_states(buck, &def, 1, &st));
  tubedem_joint_output out, sent;
  memset(&sent, 0x6B, sizeof sent);

#define EXPECT_UNTOUCHED(call, want)                                                       \
  do {                                                                                     \
    out = sent;                                                                            \
    assert_int_equal((call), (want));                                                      \
    assert_memory_equal(&out, &sent, sizeof out);                                          \
  } while (0)

  EXPECT_UNTOUCHED(tubedem_joint_evaluate(NULL, &def, 1, &in, NULL, NULL, &out), TUBEDEM_E_INVALID);
  EXPECT_UNTOUCHED(tubedem_joint_evaluate(lin, NULL, 1, &in, NULL, NULL, &out), TUBEDEM_E_INVALID);
  EXPECT_UNTOUCHED(tubedem_joint_evaluate(lin, &def, 1, NULL, NULL, NULL, &out), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_evaluate(lin, &def, 1, &in, NULL, NULL, NULL), TUBEDEM_E_INVALID);
  /* a law with state needs both state buffers */
  memset(&st_sent, 0x2D, sizeof st_sent);
  tubedem_buckling_state so = st_sent;
  EXPECT_UNTOUCHED(tubedem_joint_evaluate(buck, &def, 1, &in, NULL, &so, &out), TUBEDEM_E_INVALID);
  assert_memory_equal(&so, &st_sent, sizeof so);
  EXPECT_UNTOUCHED(tubedem_joint_evaluate(buck, &def, 1, &in, &st, NULL, &out), TUBEDEM_E_INVALID);
#undef EXPECT_UNTOUCHED

  /* non-finite input: E_NUMERIC, and the committed state_in is intact */
  tubedem_buckling_state before = st;
  tubedem_joint_input bad = in;
  bad.rot_b[1] = NAN;
  so = st_sent;
  assert_int_equal(tubedem_joint_evaluate(buck, &def, 1, &bad, &st, &so, &out), TUBEDEM_E_NUMERIC);
  assert_memory_equal(&st, &before, sizeof st);
  bad = in;
  bad.pos_b[2] = INFINITY;
  assert_int_equal(tubedem_joint_evaluate(lin, &def, 1, &bad, NULL, NULL, &out), TUBEDEM_E_NUMERIC);
  TH_ASSERT_OK(tubedem_joint_evaluate(lin, &def, 1, &in, NULL, NULL, &out));

  /* state initialisation, bounds, springs */
  assert_int_equal(tubedem_joint_law_init_states(NULL, &def, 1, &st), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_law_init_states(buck, NULL, 1, &st), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_law_init_states(buck, &def, 1, NULL), TUBEDEM_E_INVALID);
  double k = -7, c = -7;
  assert_int_equal(tubedem_joint_law_stiffness_bound(NULL, &def, &k, &c), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_law_stiffness_bound(lin, NULL, &k, &c), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_law_stiffness_bound(lin, &def, NULL, &c), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_law_stiffness_bound(lin, &def, &k, NULL), TUBEDEM_E_INVALID);
  assert_true(k == -7 && c == -7);
  double beta[2] = {0.01, 0}, xy[40], xsent[40];
  memset(xsent, 0x4E, sizeof xsent);
  memcpy(xy, xsent, sizeof xy);
  assert_int_equal(tubedem_joint_law_springs(buck, &def, NULL, beta, xy), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_law_springs(lin, &def, NULL, NULL, xy), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_law_springs(lin, NULL, NULL, beta, xy), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_joint_law_springs(NULL, &def, NULL, beta, xy), TUBEDEM_E_INVALID);
  assert_memory_equal(xy, xsent, sizeof xy);
  assert_int_equal(tubedem_joint_law_springs(lin, &def, NULL, beta, NULL), TUBEDEM_E_INVALID);

  /* getters on NULL */
  assert_null(tubedem_joint_law_get_type(NULL));
  assert_null(tubedem_joint_law_get_params(NULL));
  assert_null(tubedem_joint_law_get_name(NULL));
  assert_int_equal(tubedem_joint_law_get_state_size(NULL), 0);
  tubedem_joint_law_destroy(lin);
  tubedem_joint_law_destroy(buck);
}

/* ------------------------------------------------------------------------ */
/* Allocator                                                                 */
/* ------------------------------------------------------------------------ */

enum { MAX_BLOCKS = 16 };

/* A bump allocator over a static arena that records every block, checks the
 * alignment contract and the size given back to free. fail_at = k makes the
 * k-th allocation (1-based) fail. */
typedef struct counting {
  _Alignas(64) unsigned char arena[1 << 15];
  size_t used;
  void *ptr[MAX_BLOCKS];
  size_t size[MAX_BLOCKS];
  int live[MAX_BLOCKS];
  int n_alloc, n_free, n_bad_free, n_calls, fail_at;
  size_t bytes_live;
} counting;

static void *count_alloc(size_t size, size_t align, void *user)
{
  counting *c = user;
  c->n_calls++;
  /* align is a power of two, at most 64 (base.h) */
  assert_true(align > 0 && align <= 64 && (align & (align - 1)) == 0);
  assert_true(size > 0);
  if (c->n_calls == c->fail_at || c->n_alloc == MAX_BLOCKS)
    return NULL;
  size_t start = (c->used + align - 1) / align * align;
  if (start + size > sizeof c->arena)
    return NULL;
  void *p = c->arena + start;
  c->used = start + size;
  c->ptr[c->n_alloc] = p;
  c->size[c->n_alloc] = size;
  c->live[c->n_alloc] = 1;
  c->n_alloc++;
  c->bytes_live += size;
  assert_int_equal((uintptr_t)p % align, 0);
  return p;
}

static void count_free(void *ptr, size_t size, void *user)
{
  counting *c = user;
  for (int i = 0; i < c->n_alloc; i++) {
    if (c->ptr[i] == ptr && c->live[i]) {
      if (c->size[i] != size)
        c->n_bad_free++;
      c->live[i] = 0;
      c->n_free++;
      c->bytes_live -= c->size[i];
      return;
    }
  }
  c->n_bad_free++; /* not ours, or freed twice */
}

static counting counter;

static void counting_reset(int fail_at)
{
  memset(&counter, 0, sizeof counter);
  counter.fail_at = fail_at;
}

static void test_allocator_balance(void **unused)
{
  (void)unused;
  tubedem_bending_params p = th_params_default();
  for (int li = 0; li < 4; li++) {
    counting_reset(0);
    tubedem_allocator a = {count_alloc, count_free, &counter};
    tubedem_joint_law *law = NULL;
    tubedem_error err;
    TH_ASSERT_OK(tubedem_joint_law_create(builtin(li), &p, &a, &law, &err));
    assert_true(counter.n_alloc >= 1); /* the law was made with our allocator */
    /* the library copied both the allocator and the parameters */
    a.alloc = NULL;
    a.free = NULL;
    a.user_data = NULL;
    double kb = p.kb;
    p.kb = -1;
    const tubedem_bending_params *lp = tubedem_joint_law_get_params(law);
    assert_true(lp->kb == kb);
    p.kb = kb;
    /* the law works from our memory */
    tubedem_joint_def def = th_def_tube(8.24e-3, 0.64e-3, 0.2 / 7, 20);
    tubedem_buckling_state st;
    TH_ASSERT_OK(tubedem_joint_law_init_states(law, &def, 1, &st));
    double phi[3] = {0.05, 0, 0};
    tubedem_joint_input in;
    th_joint_input_simple(&in, phi);
    th_eval1(law, &def, &in, &st, &st);
    assert_true(counter.bytes_live > 0);
    tubedem_joint_law_destroy(law);
    assert_int_equal(counter.n_free, counter.n_alloc);
    assert_int_equal(counter.n_bad_free, 0);
    assert_int_equal(counter.bytes_live, 0);

    /* every allocation failing in turn: E_NOMEM, *out untouched, and what
     * had been allocated is given back */
    int total = counter.n_alloc;
    for (int fail = 1; fail <= total; fail++) {
      counting_reset(fail);
      tubedem_allocator af = {count_alloc, count_free, &counter};
      law = SENTINEL_LAW;
      assert_int_equal(tubedem_joint_law_create(builtin(li), &p, &af, &law, &err),
                       TUBEDEM_E_NOMEM);
      assert_ptr_equal(law, SENTINEL_LAW);
      assert_non_null(strstr(err.message, "memory"));
      assert_int_equal(counter.n_free, counter.n_alloc);
      assert_int_equal(counter.n_bad_free, 0);
      assert_int_equal(counter.bytes_live, 0);
    }
    /* invalid parameters are refused before anything is allocated */
    counting_reset(0);
    tubedem_allocator ai = {count_alloc, count_free, &counter};
    tubedem_bending_params bad = p;
    bad.kb = NAN;
    law = SENTINEL_LAW;
    assert_int_equal(tubedem_joint_law_create(builtin(li), &bad, &ai, &law, &err),
                     TUBEDEM_E_INVALID);
    assert_int_equal(counter.n_calls, 0);
  }
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_bad_params),
      cmocka_unit_test(test_bad_init_calls),
      cmocka_unit_test(test_bad_defs),
      cmocka_unit_test(test_bad_vtables),
      cmocka_unit_test(test_bad_kernel_calls),
      cmocka_unit_test(test_allocator_balance),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
