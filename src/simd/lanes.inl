/*
 * Vector lanes for the batched kernels (GCC/Clang vector extensions): TD_W
 * doubles per register, one item (body, joint, pair) per lane. Included
 * through batches.inl by each per-ISA unit (isa/) after it defines TD_W.
 *
 * The rule every batched kernel keeps: each lane does the same IEEE
 * operations, in the same order, as the scalar kernel it stands for, so the
 * bits are the same on every variant and every CPU. Hence no FMA: the
 * whole library is compiled with -ffp-contract=off (CMakeLists.txt), so no
 * compiler fuses a * b + c, although -mavx512f brings FMA instructions with
 * it (GCC would not contract in ISO C mode anyway, Clang would); and
 * branches become selections
 * between values both sides compute. A lane on a rare branch the batch does
 * not render is handed back to the scalar kernel. (Which NaN comes out of
 * an operation on NaNs depends on the operands' order in the instruction,
 * which the compiler picks: a NaN is a NaN in every variant, but its bits
 * may differ. A NaN fails the step, so nothing depends on them.)
 */
#ifndef TUBEDEM_SIMD_LANES_INL
#define TUBEDEM_SIMD_LANES_INL

#include <math.h>
#include <stddef.h>
#include <string.h>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#ifndef TD_W
#error "define TD_W (2, 4 or 8) before including simd/lanes.inl"
#endif

/* TD_EACH(X) is X(0) X(1) ... X(TD_W - 1): per-lane code with constant
 * lane numbers. A loop over the lanes, even of constant length, is not
 * always unrolled at -O2, and a variable lane index spills the vector to
 * the stack (measured: the batches ran twice the instructions they need). */
#if TD_W == 2
#define TD_EACH(X) X(0) X(1)
#elif TD_W == 4
#define TD_EACH(X) X(0) X(1) X(2) X(3)
#elif TD_W == 8
#define TD_EACH(X) X(0) X(1) X(2) X(3) X(4) X(5) X(6) X(7)
#else
#error "TD_W must be 2, 4 or 8"
#endif

/*
 * TD_TAIL_N: how many rows the lanes cover. A variant (isa/avx2.c, isa/avx512.c)
 * keeps it TD_W, so lane l is row l. Its tails (tail_lanes.inl: 3 items of
 * four lanes, 5 to 7 of eight) are built with TD_TAIL_N = n: lanes n.. repeat
 * the last row, by the same operations on the same inputs, so to the same
 * bits, and store it again with the same value. One batch of eight then
 * does what had been a batch of four and a moved-back one (or one of two
 * for the rest), reading and writing rows 0..n-1 only. A lane a kernel hands to
 * the C library (a joint bent far) is handed once per row (td_first_lanes,
 * vrepeat). TD_ROW(l) is lane l's row; a kernel indexes its items by it
 * wherever it takes a lane's item by hand. (Lanes 4..7 as rows n-4..n-1,
 * two overlapping groups of four, measured faster in some interleaved
 * rounds and slower in others: no better overall.)
 */
#ifndef TD_TAIL_N
#define TD_TAIL_N TD_W
#endif
#if TD_TAIL_N > TD_W || TD_TAIL_N < 1
#error "TD_TAIL_N: 1 to TD_W"
#endif
#define TD_ROW(l) ((size_t)((l) < TD_TAIL_N ? (l) : TD_TAIL_N - 1))

/* The table a batch function hands a call of n < TD_W items to: the next
 * narrower variant's (TD_NARROWER, set by the including file), unless the
 * file sets TD_TAIL_OR_NARROWER itself (isa/avx2.c, isa/avx512.c: their
 * tails). */
#ifndef TD_TAIL_OR_NARROWER
#define TD_TAIL_OR_NARROWER(n) (&TD_NARROWER)
#endif

typedef double td_vd __attribute__((vector_size(8 * TD_W)));
typedef __typeof__((td_vd){0} < (td_vd){0}) td_vm; /* what a comparison gives */

static inline td_vd vsplat(double x) { return (td_vd){0} + x; }

/* m ? a : b, lane by lane (m from a comparison: all ones or all zeros) */
static inline td_vd vsel(td_vm m, td_vd a, td_vd b) { return (td_vd)((m & (td_vm)a) | (~m & (td_vm)b)); }

/* Lane l of the result is p[TD_ROW(l) * stride]: one field of TD_W structs, built in
 * registers from scalar loads (the structs are not laid out by field, and a
 * vector load of values just stored one at a time would stall on store
 * forwarding). */
static inline td_vd vld(const double *p, size_t stride)
{
#if TD_W == 2
  return (td_vd){p[0], p[TD_ROW(1) * stride]};
#elif TD_W == 4
  return (td_vd){p[0], p[TD_ROW(1) * stride], p[TD_ROW(2) * stride], p[TD_ROW(3) * stride]};
#elif TD_W == 8
  return (td_vd){p[0],
                 p[TD_ROW(1) * stride],
                 p[TD_ROW(2) * stride],
                 p[TD_ROW(3) * stride],
                 p[TD_ROW(4) * stride],
                 p[TD_ROW(5) * stride],
                 p[TD_ROW(6) * stride],
                 p[TD_ROW(7) * stride]};
#else
#error "TD_W must be 2, 4 or 8"
#endif
}

/* the same from TD_W pointers (gathered items) */
static inline td_vd vldp(const double *const *p, size_t off)
{
#if TD_W == 2
  return (td_vd){p[0][off], p[1][off]};
#elif TD_W == 4
  return (td_vd){p[0][off], p[1][off], p[2][off], p[3][off]};
#else
  return (td_vd){p[0][off], p[1][off], p[2][off], p[3][off],
                 p[4][off], p[5][off], p[6][off], p[7][off]};
#endif
}

static inline void vst(double *p, size_t stride, td_vd v)
{
#define TD_ST(l) p[TD_ROW(l) * stride] = v[l];
  TD_EACH(TD_ST)
#undef TD_ST
}

/*
 * Fields 0..n-1 of TD_W structs at p, stride doubles apart: v[k] lane l is
 * p[TD_ROW(l) * stride + k]. With four lanes and AVX, each group of four fields is
 * four 32-byte loads and a 4 x 4 transpose in registers (12 instructions for
 * what vld does in 20); with eight and AVX-512F two such transposes joined;
 * the rest go field by field. For rows not just written field by field
 * (the last step's states): a 32-byte load of bytes still in the store
 * buffer from 8-byte stores is not forwarded and waits for them. (The
 * fused kick's moved-back tail reloads rows its first batch has just stored
 * by rows; storing them in the groups vld_row loads measured no faster.)
 */
#if (TD_W == 4 || TD_W == 8) && defined(__AVX__)
/* the rows of lanes l0..l0 + 3 (TD_ROW: p, p + stride, p + 2 stride and
 * p + 3 stride for l0 = 0), four doubles each, transposed: c[j] holds field
 * j of the four */
static inline __attribute__((always_inline)) void td_ld4x4r(const double *p, size_t stride, int l0, __m256d *c)
{
  const __m256d r0 = _mm256_loadu_pd(p + TD_ROW(l0) * stride), r1 = _mm256_loadu_pd(p + TD_ROW(l0 + 1) * stride),
                r2 = _mm256_loadu_pd(p + TD_ROW(l0 + 2) * stride), r3 = _mm256_loadu_pd(p + TD_ROW(l0 + 3) * stride);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/* the inverse: field j of four structs in c[j], stored as four rows */
static inline __attribute__((always_inline)) void td_st4x4r(double *p, size_t stride, int l0, const __m256d *c)
{
  const __m256d t0 = _mm256_unpacklo_pd(c[0], c[1]), t1 = _mm256_unpackhi_pd(c[0], c[1]);
  const __m256d t2 = _mm256_unpacklo_pd(c[2], c[3]), t3 = _mm256_unpackhi_pd(c[2], c[3]);
  _mm256_storeu_pd(p + TD_ROW(l0) * stride, _mm256_permute2f128_pd(t0, t2, 0x20));
  _mm256_storeu_pd(p + TD_ROW(l0 + 1) * stride, _mm256_permute2f128_pd(t1, t3, 0x20));
  _mm256_storeu_pd(p + TD_ROW(l0 + 2) * stride, _mm256_permute2f128_pd(t0, t2, 0x31));
  _mm256_storeu_pd(p + TD_ROW(l0 + 3) * stride, _mm256_permute2f128_pd(t1, t3, 0x31));
}
#endif

static inline __attribute__((always_inline)) void vld_row(const double *p, size_t stride, td_vd *v, int n)
{
  int k = 0;
#if TD_W == 8 && defined(__AVX512F__)
  /* two 4 x 4 transposes, lanes 0-3 and 4-7 */
  for (; k + 4 <= n; k += 4) {
    __m256d lo[4], hi[4];
    td_ld4x4r(p + k, stride, 0, lo);
    td_ld4x4r(p + k, stride, 4, hi);
    for (int j = 0; j < 4; j++)
      v[k + j] = (td_vd)_mm512_insertf64x4(_mm512_castpd256_pd512(lo[j]), hi[j], 1);
  }
#endif
#if TD_W == 4 && defined(__AVX__)
  for (; k + 4 <= n; k += 4)
    td_ld4x4r(p + k, stride, 0, (__m256d *)&v[k]);
#endif
  for (; k < n; k++)
    v[k] = vld(p + k, stride);
}

/* The inverse of vld_row: fields 0..n-1 of TD_W structs stored, groups of
 * four as a transpose and four 32-byte stores (the fields' later readers
 * load them one at a time, which the store buffer forwards). */
static inline __attribute__((always_inline)) void vst_row(double *p, size_t stride, const td_vd *v, int n)
{
  int k = 0;
#if TD_W == 8 && defined(__AVX512F__)
  for (; k + 4 <= n; k += 4) {
    __m256d lo[4], hi[4];
    for (int j = 0; j < 4; j++) {
      lo[j] = _mm512_castpd512_pd256((__m512d)v[k + j]);
      hi[j] = _mm512_extractf64x4_pd((__m512d)v[k + j], 1);
    }
    td_st4x4r(p + k, stride, 0, lo);
    td_st4x4r(p + k, stride, 4, hi);
  }
#endif
#if TD_W == 4 && defined(__AVX__)
  for (; k + 4 <= n; k += 4)
    td_st4x4r(p + k, stride, 0, (const __m256d *)&v[k]);
#endif
  for (; k < n; k++)
    vst(p + k, stride, v[k]);
}

/* sqrt: correctly rounded in every form, so the scalar's bits */
static inline td_vd vsqrt(td_vd x)
{
#if TD_W == 8 && defined(__AVX512F__)
  return (td_vd)_mm512_sqrt_pd((__m512d)x);
#elif TD_W == 4 && defined(__AVX__)
  return (td_vd)_mm256_sqrt_pd((__m256d)x);
#elif TD_W == 2 && defined(__SSE2__)
  return (td_vd)_mm_sqrt_pd((__m128d)x);
#endif
  td_vd r;
#define TD_SQ(l) r[l] = sqrt(x[l]);
  TD_EACH(TD_SQ)
#undef TD_SQ
  return r;
}

/* A vector's lanes to and from memory, for the rare lane that a batch
 * hands to a scalar function (a variable lane index on the vector itself
 * would spill it anyway). */
static inline void vget(double *a, td_vd v) { memcpy(a, &v, sizeof v); }
static inline td_vd vput(const double *a)
{
  td_vd v;
  memcpy(&v, a, sizeof v);
  return v;
}

/* The lowest lane with lane l's row (l itself unless l repeats a row), and
 * the lanes that repeat none, as bits: constants once inlined. A lane
 * handed to the C library is handed once per row; vrepeat() gives the
 * repeats their first lane's value, the same bits. */
static inline int td_first_lane(int l)
{
  for (int m = 0; m < l; m++)
    if (TD_ROW(m) == TD_ROW(l))
      return m;
  return l;
}

static inline unsigned td_first_lanes(void)
{
  unsigned r = 0;
  for (int l = 0; l < TD_W; l++)
    r |= (unsigned)(td_first_lane(l) == l) << l;
  return r;
}

static inline void vrepeat(double *a)
{
  for (int l = 0; l < TD_W; l++)
    a[l] = a[td_first_lane(l)];
}

/* the lanes where m is clear, as bits */
static inline unsigned vmask_clear(td_vm m)
{
  unsigned r = 0;
#define TD_MC(l) r |= (unsigned)(m[l] == 0) << (l);
  TD_EACH(TD_MC)
#undef TD_MC
  return r;
}

/* td_axis_of (kernels/body.h): the body axis of unit quaternions q */
static inline void vaxis(const td_vd *q, td_vd *n)
{
  n[0] = 2.0 * (q[1] * q[3] + q[0] * q[2]);
  n[1] = 2.0 * (q[2] * q[3] - q[0] * q[1]);
  n[2] = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
}

/* On leaving a batch for code without AVX: a dirty upper half of the vector
 * registers makes every later SSE instruction wait on a merge (measured:
 * the step's SSE code after an AVX batch ran markedly slower). GCC adds
 * this itself at most returns, but not where vectors pass by value. */
static inline void vleave(void)
{
#if defined(__AVX__)
  _mm256_zeroupper();
#endif
}

#endif
