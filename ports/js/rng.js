// Randomness reproducible bit for bit (spec/randomness.md, I-11, I-15), and the outcome draw of
// a stochastic transition table (spec/extensions.md, E-2.3).
import { exp } from "./exp.js";
import { ArrayError, argmax, checkTemperature, interval, max, vector } from "./equations.js";

const MASK = (1n << 64n) - 1n;

/** Advance splitmix64 once: [new state, output], all mod 2^64. */
export function splitmix64Next(state) {
  state = (state + 0x9e3779b97f4a7c15n) & MASK;
  let z = state;
  z = ((z ^ (z >> 30n)) * 0xbf58476d1ce4e5b9n) & MASK;
  z = ((z ^ (z >> 27n)) * 0x94d049bb133111ebn) & MASK;
  return [state, z ^ (z >> 31n)];
}

/** U = (z >> 11) * 2^-53, in [0, 1). */
export const toUniform = (z) => Number(z >> 11n) * 2 ** -53;

export class SplitMix64 {
  constructor(seed) {
    this.state = BigInt(seed) & MASK;
  }
  nextU64() {
    let z;
    [this.state, z] = splitmix64Next(this.state);
    return z;
  }
  uniform() {
    return toUniform(this.nextU64());
  }
}

/** A uniform argument of the draws: a finite number in [0, 1) (N-7). */
const checkUniform = (u) => interval("u", u, 0, 1, false, true);

/** Boltzmann draw with one uniform: the lowest a with u * tot < w_0 + ... + w_a. */
export function softmaxDraw(values, temperature, u, check = true) {
  if (check) {
    vector("values", values);
    checkTemperature(temperature);
    checkUniform(u);
  }
  const m = max(values);
  const w = values.map((v) => exp((v - m) / temperature));
  let total = 0;
  for (const x of w) total += x;
  const threshold = u * total;
  let acc = 0;
  for (let a = 0; a < w.length; a++) {
    acc += w[a];
    if (threshold < acc) return a;
  }
  return w.length - 1;
}

/** Explore iff u < epsilon, then a = min(A - 1, floor(u / epsilon * A)); else greedy. */
export function epsilonGreedyDraw(values, epsilon, u, check = true) {
  if (check) {
    vector("values", values);
    interval("epsilon", epsilon, 0, 1, false, false);
    checkUniform(u);
  }
  const n = values.length;
  return u < epsilon ? Math.min(n - 1, Math.floor((u / epsilon) * n)) : argmax(values);
}

/**
 * Eq. (E-2.3): the lowest k with u < S_k, S_k = fl(S_{k-1} + p_k) the running sums in listed
 * order; if there is none, the last k with p_k > 0. An outcome of probability 0 is never drawn.
 */
export function outcomeDraw(probabilities, u, check = true) {
  if (check) {
    vector("probabilities", probabilities);
    if (!probabilities.every((p) => p >= 0 && p <= 1)) {
      throw new ArrayError("probabilities must lie in [0, 1]");
    }
    if (!probabilities.some((p) => p > 0)) throw new ArrayError("probabilities must hold a positive one");
    checkUniform(u);
  }
  let total = 0;
  let last = 0;
  for (let k = 0; k < probabilities.length; k++) {
    total += probabilities[k];
    if (u < total) return k;
    if (probabilities[k] > 0) last = k;
  }
  return last;
}
