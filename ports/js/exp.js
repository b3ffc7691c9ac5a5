// exp(x) bit for bit as the C library of the reference machine computes it (I-11).
//
// Math.exp (V8's fdlibm port) differs from glibc's exp in the last bit on about 2% of the
// softmax arguments of the trial vectors, so this port carries glibc's algorithm (>= 2.28,
// from Arm's optimized-routines) as its x86-64 FMA build runs it: the compiler fused eight
// multiply-adds, reproduced here with an exactly rounded emulated fma. Set
// SUBGOAL_RL_EXP=math to use Math.exp instead (see docs/porting.md for what that changes).
import { EXP_TABLE } from "./exp-table.js";

const F64 = new Float64Array(1);
const U32 = new Uint32Array(F64.buffer); // little endian: U32[0] low word, U32[1] high word

const INV_LN2_N = 184.6649652337873; // 128 / ln 2
const NEG_LN2_HI_N = -0.005415212348111709; // -ln 2 / 128, high part (trailing zeros)
const NEG_LN2_LO_N = -1.2864023111638346e-14; // the low part
const C2 = 0.49999999999996786;
const C3 = 0.16666666666665886;
const C4 = 0.0416666808410674;
const C5 = 0.008333335853059549;
const SHIFT = 6755399441055744.0; // 1.5 * 2^52: kd = x * 128/ln2 rounded to an integer

function fromBits(bits) {
  U32[0] = Number(bits & 0xffffffffn);
  U32[1] = Number(bits >> 32n);
  return F64[0];
}

const TAIL = [];
const SCALE = []; // 2^(j/128) rounded, in [1, 2)
for (let j = 0; j < 128; j++) {
  TAIL.push(fromBits(EXP_TABLE[2 * j]));
  SCALE.push(fromBits(EXP_TABLE[2 * j + 1] + (BigInt(j) << 45n)));
}

/** 2^e for an integer e in -1022..1023, built from its bits (exact). */
function pow2(e) {
  U32[0] = 0;
  U32[1] = (e + 1023) << 20;
  return F64[0];
}

// --- an exactly rounded fma(a, b, c) = RN(a * b + c) from binary64 operations --------------
// Boldo & Melquiond, "Emulation of FMA and correctly rounded sums: proved algorithms using
// rounding to odd", IEEE Trans. Computers 57(4), 2008: RN(th + RO(tl + ul)) where
// uh + ul = a * b and th + tl = c + uh exactly. Valid without overflow or underflow, which
// holds for every operand exp() passes (|values| between 2^-1100 and 2^60).

const SPLIT = 134217729; // 2^27 + 1 (Veltkamp)

function fma(a, b, c) {
  const uh = a * b;
  let t = SPLIT * a;
  const ah = t - (t - a);
  const al = a - ah;
  t = SPLIT * b;
  const bh = t - (t - b);
  const bl = b - bh;
  const ul = ah * bh - uh + ah * bl + al * bh + al * bl;
  const th = c + uh;
  const bv = th - c;
  const tl = c - (th - bv) + (uh - bv);
  return th + addRoundToOdd(tl, ul);
}

/** a + b rounded to odd: if inexact and the nearest result is even, step one ulp inwards. */
function addRoundToOdd(a, b) {
  const s = a + b;
  const bv = s - a;
  const e = a - (s - bv) + (b - bv);
  if (e === 0) return s;
  F64[0] = s;
  if (U32[0] & 1) return s;
  if (e > 0 === s > 0) {
    U32[0] += 1; // even low word: no carry
  } else if (U32[0] === 0) {
    U32[0] = 0xffffffff;
    U32[1] -= 1;
  } else {
    U32[0] -= 1;
  }
  return F64[0];
}

// --- exp ----------------------------------------------------------------------------------

/** glibc's exp; `fused` computes a * b + c (an exact fma by default, as the FMA build). */
function glibcExp(x, fused = fma) {
  F64[0] = x;
  let abstop = (U32[1] >>> 20) & 0x7ff;
  if (abstop - 0x3c9 >= 0x3f || abstop < 0x3c9) {
    if (abstop < 0x3c9) return 1.0 + x; // |x| < 2^-54 (0 included)
    if (abstop >= 0x409) {
      // |x| >= 1024
      if (x === -Infinity) return 0.0;
      if (abstop >= 0x7ff) return 1.0 + x; // +inf or NaN
      return x < 0 ? 0.0 : Infinity;
    }
    abstop = 0; // 512 <= |x| < 1024: the special case below
  }
  const kd0 = fused(x, INV_LN2_N, SHIFT);
  const n = kd0 - SHIFT; // an integer, |n| < 2^18
  let r = fused(n, NEG_LN2_HI_N, x);
  r = fused(n, NEG_LN2_LO_N, r);
  const j = n & 127;
  const e = n >> 7; // floor(n / 128)
  const r2 = r * r;
  const t0 = r + TAIL[j];
  const p23 = fused(r, C3, C2);
  const p45 = fused(r, C5, C4);
  const t1 = fused(p23, r2, t0);
  const tmp = fused(r2 * r2, p45, t1);
  if (abstop !== 0) {
    const scale = SCALE[j] * pow2(e);
    return fused(scale, tmp, scale);
  }
  if (n > 0) {
    const scale = SCALE[j] * pow2(e - 1009);
    return fused(scale, tmp, scale) * pow2(1009);
  }
  // k < 0: the result may be subnormal; round once at the right precision (glibc's own steps)
  const scale = SCALE[j] * pow2(e + 1022);
  const st = scale * tmp;
  let y = scale + st;
  if (y < 1.0) {
    let lo = scale - y + st;
    const hi = 1.0 + y;
    lo = 1.0 - hi + y + lo;
    y = lo + hi - 1.0;
    if (y === 0) y = 0.0;
  }
  return y * pow2(-1022);
}

export const exp = process.env.SUBGOAL_RL_EXP === "math" ? Math.exp : glibcExp;
export { fma, glibcExp };
