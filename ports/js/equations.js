// Eqs. (3)-(16) on the action values of one state, with the reference's input checks.
// Arithmetic order is normative (spec/numerics.md): v = q[a]; v += (c[i] * d[i]) * q_sub[i][a]
// in ascending i; argmax ties go to the lowest index; coefficients below 2^-1022 flush to 0.

export class SubgoalError extends Error {
  get name() {
    return this.constructor.name;
  }
}
export class ParameterError extends SubgoalError {}
export class ArrayError extends SubgoalError {}
export class GraphError extends SubgoalError {}
export class MapError extends SubgoalError {}

export const SMALLEST_NORMAL = 2.2250738585072014e-308;

// --- checks (spec/numerics.md: parameter domains, shapes) ----------------------------------

const isNumber = (x) => typeof x === "number";

export function real(name, x) {
  if (!isNumber(x) || !Number.isFinite(x)) {
    throw new ParameterError(`${name} must be a finite real number, got ${x}`);
  }
  return x;
}

export function interval(name, x, lo, hi, loOpen, hiOpen) {
  real(name, x);
  if ((loOpen ? x <= lo : x < lo) || (hiOpen ? x >= hi : x > hi)) {
    const range = `${loOpen ? "(" : "["}${lo}, ${hi}${hiOpen ? ")" : "]"}`;
    throw new ParameterError(`${name} must lie in ${range}, got ${x}`);
  }
  return x;
}

export const checkAlpha = (x) => interval("alpha", x, 0, 1, true, false);
export const checkGamma = (x) => interval("gamma", x, 0, 1, false, true);
export const checkBeta = (x) => interval("beta", x, 0, 1, true, true);
export const checkDelta = (x, name = "delta") => interval(name, x, 0, 1, true, false);
export const checkTemperature = (x) => interval("temperature", x, 0, Infinity, true, true);
export const checkCoefficient = (name, x) => interval(name, x, 0, Infinity, false, true);

export function checkDeltas(values, n) {
  if (!Array.isArray(values) || values.length !== n) {
    throw new ParameterError(`delta must have one value per subgoal (${n})`);
  }
  return values.map((v, i) => checkDelta(v, `delta[${i}]`));
}

/** One state's row: a non-empty array of finite numbers. */
export function vector(name, a) {
  if (!Array.isArray(a) || !a.every(isNumber)) {
    throw new ArrayError(`${name} must be a 1-d array of numbers`);
  }
  if (a.length === 0) throw new ArrayError(`${name} must hold at least one action`);
  if (!a.every(Number.isFinite)) throw new ArrayError(`${name} must hold finite values only`);
  return a;
}

/** n rows of `width` finite numbers (n may be 0). */
export function matrix(name, rows, width) {
  if (!Array.isArray(rows)) throw new ArrayError(`${name} must be a 2-d array`);
  for (const row of rows) {
    vector(name, row);
    if (row.length !== width) throw new ArrayError(`${name} rows must have ${width} actions`);
  }
  return rows;
}

function sameLength(a, b) {
  if (a.length !== b.length) throw new ArrayError("the action vectors differ in length");
}

function coefficients(name, a, n) {
  if (!Array.isArray(a) || !a.every(isNumber) || a.length !== n) {
    throw new ArrayError(`${name} must have shape (${n},)`);
  }
  if (!a.every((x) => Number.isFinite(x) && x >= 0)) {
    throw new ParameterError(`${name} must hold finite coefficients >= 0`);
  }
  return a;
}

/** q (A,), qSub (n, A), c and d (n,). */
export function checkRows(q, qSub, c, d) {
  vector("q", q);
  matrix("q_sub", qSub, q.length);
  coefficients("c", c, qSub.length);
  coefficients("d", d, qSub.length);
}

export function checkPair(qi, qt, name = "q_tilde_i") {
  vector("q_i", qi);
  vector(name, qt);
  sameLength(qi, qt);
}

// --- the equations -------------------------------------------------------------------------

export const flushToZero = (x) => (x < SMALLEST_NORMAL ? 0.0 : x);

export function max(v) {
  let m = v[0];
  for (let a = 1; a < v.length; a++) if (v[a] > m) m = v[a];
  return m;
}

/** Eqs. (7)(8): the lowest index of a maximum. */
export function argmax(v) {
  let best = 0;
  for (let a = 1; a < v.length; a++) if (v[a] > v[best]) best = a;
  return best;
}

/** Eq. (3), and (4) with a virtual reward; qNext null: a terminal transition. */
export function qLearningUpdate(qsa, reward, qNext, alpha, gamma, check = true) {
  if (check) {
    real("q_sa", qsa);
    real("reward", reward);
    checkAlpha(alpha);
    checkGamma(gamma);
    if (qNext !== null) vector("q_next", qNext);
  }
  const target = qNext === null ? reward : reward + gamma * max(qNext);
  return qsa + alpha * (target - qsa);
}

function weightedSum(q, qSub, c, d, indices) {
  const v = Array.from(q);
  for (const i of indices) {
    const w = c[i] * d[i];
    const row = qSub[i];
    for (let a = 0; a < v.length; a++) v[a] += w * row[a];
  }
  return v;
}

/** Eq. (5): Q_A = Q + sum_i c_i d_i Q_i. */
export function compositeQ(q, qSub, c, d, check = true) {
  if (check) checkRows(q, qSub, c, d);
  return weightedSum(q, qSub, c, d, qSub.keys());
}

/** Eq. (6): Q~_i = Q + sum_{j in R_i} c_j d_j Q_j, j ascending. */
export function qTilde(q, qSub, c, d, downstream, check = true) {
  const indices = [...downstream].sort((x, y) => x - y);
  if (check) {
    checkRows(q, qSub, c, d);
    const ok = indices.every((j, k) => Number.isInteger(j) && j >= 0 && j < qSub.length && j !== indices[k - 1]);
    if (!ok) throw new ArrayError(`downstream must hold distinct indices in 0..${qSub.length - 1}`);
  }
  return weightedSum(q, qSub, c, d, indices);
}

export function greedy(name, v, check = true) {
  if (check) vector(name, v);
  return argmax(v);
}

/** Eq. (9). */
export function preconditionsHold(qi, qt, check = true) {
  if (check) checkPair(qi, qt);
  return max(qi) > 0 && max(qt) > 0;
}

/** A_i(s) of Eq. (15): the actions Q_i prefers to a~*_i, ascending. */
export function conflictActions(qi, qt, check = true) {
  if (check) checkPair(qi, qt);
  const star = qi[argmax(qt)];
  const actions = [];
  for (let a = 0; a < qi.length; a++) if (qi[a] > star) actions.push(a);
  return actions;
}

/** Eq. (10) under (9), I-3. */
export function isRedundant(qi, qt, check = true) {
  if (check) checkPair(qi, qt);
  return preconditionsHold(qi, qt, false) && conflictActions(qi, qt, false).length === 0;
}

/** Eq. (12) under (9), I-3. */
export function isHarmful(qi, qt, check = true) {
  if (check) checkPair(qi, qt);
  return preconditionsHold(qi, qt, false) && conflictActions(qi, qt, false).length > 0;
}

/** Eq. (11). */
export function reduceC(ci, beta, check = true) {
  if (check) {
    checkCoefficient("c_i", ci);
    checkBeta(beta);
  }
  return flushToZero(beta * ci);
}

/** Eq. (15): d° = m / c_i, m the minimum ratio over A_i(s) (ascending, strict <). */
export function dCirc(qi, qt, ci, check = true) {
  if (check) {
    checkPair(qi, qt);
    checkCoefficient("c_i", ci);
  }
  const star = argmax(qt);
  let m = Infinity;
  for (const a of conflictActions(qi, qt, false)) {
    let num = qt[star] - qt[a];
    let den = qi[a] - qi[star];
    if (!Number.isFinite(num) || !Number.isFinite(den)) {
      // a difference of finite values overflowed: halve the operands first (exact)
      num = 0.5 * qt[star] - 0.5 * qt[a];
      den = 0.5 * qi[a] - 0.5 * qi[star];
    }
    const ratio = num / den;
    if (ratio < m) m = ratio;
  }
  return ci === 0 || m === Infinity ? Infinity : m / ci;
}

/** Eq. (16). */
export function updateD(di, dCircI, deltaI, check = true) {
  if (check) {
    checkCoefficient("d_i", di);
    if (!isNumber(dCircI) || !(dCircI >= 0)) {
      throw new ParameterError(`d_circ_i must be >= 0 (+inf allowed), got ${dCircI}`);
    }
    checkDelta(deltaI, "delta_i");
  }
  if (!(di > dCircI)) return di;
  const x = (1.0 - deltaI) * di + deltaI * dCircI;
  return flushToZero(x > di ? di : x < dCircI ? dCircI : x);
}
