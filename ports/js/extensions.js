// Extensions (spec/extensions.md). E-1: the judgement against a goal table Q_F, and the two
// rejected candidates kept beside it; off unless a trial names it in `extensions`. E-2: the
// slip of a move (the trial's `slip` p, 0 by default: no slip, no draw). E-3: the share of a
// subgoal's verdicts that found it harmful.
import * as eq from "./equations.js";

/** The extensions a trial may name, and the judgement of the control each selects. */
export const EXTENSIONS = { "E-1": "goal", "E-1-informed": "informed", "E-1-moved": "moved" };
export const JUDGEMENTS = ["paper", "goal", "informed", "moved"];

/** Whether a judgement reads Q_F: E-1 itself and the candidate (E-1.3). */
export const usesGoal = (judgement) => judgement === "goal" || judgement === "informed";

/** Eq. (E-1.1): r_F = 1 on the transition that reaches F (in a grid world: the terminal one). */
export const goalReward = (reached) => (reached ? 1.0 : 0.0);

/** Eq. (E-1.2): Q~^F_i = Q_F + sum_{j in R_i} c_j d_j Q_j, with the arithmetic of (6). */
export function goalQTilde(qF, qSub, c, d, downstream, check = true) {
  return eq.qTilde(qF, qSub, c, d, downstream, check);
}

/** Eq. (E-1.3), rejected: exists a Q_i(s,a) > 0 and exists a Q~^F_i(s,a) > 0. */
export function informedPreconditionsHold(qi, qft, check = true) {
  if (check) eq.checkPair(qi, qft, "q_f_tilde_i");
  return eq.max(qi) > 0 && eq.max(qft) > 0;
}

/** Eq. (E-1.4), rejected: exists a Q_i(s,a) > 0 and exists a Q~_i(s,a) != 0 (-0.0 is 0). */
export function movedPreconditionsHold(qi, qt, check = true) {
  if (check) eq.checkPair(qi, qt);
  return eq.max(qi) > 0 && qt.some((x) => x !== 0);
}

/** The judgement of a list of extension names: at most one, known (a ParameterError else). */
export function judgementOf(extensions) {
  if (!Array.isArray(extensions)) throw new eq.ParameterError("extensions must be a list of names");
  for (const name of extensions) {
    if (typeof name !== "string" || !Object.hasOwn(EXTENSIONS, name)) {
      throw new eq.ParameterError(`unknown extension ${name}`);
    }
  }
  if (extensions.length > 1) throw new eq.ParameterError("at most one E-1 variant can be on");
  return extensions.length ? EXTENSIONS[extensions[0]] : "paper";
}

/** Check the judgement and its Q_F row: Q_F(s, .) iff the judgement reads it, of Q's width. */
export function checkJudgement(judgement, qF, qS) {
  if (!JUDGEMENTS.includes(judgement)) throw new eq.ParameterError(`unknown judgement ${judgement}`);
  if (!usesGoal(judgement)) {
    if (qF !== null) throw new eq.ParameterError(`the judgement ${judgement} takes no q_f_s`);
    return;
  }
  if (qF === null) throw new eq.ParameterError(`the judgement ${judgement} needs q_f_s`);
  eq.vector("q_f_s", qF);
  if (qF.length !== qS.length) throw new eq.ArrayError("q_f_s and q_s differ in length");
}

/** E-2: a slip probability p, 0 <= p < 1 (a finite number; a bool or a string refused). */
export const checkSlip = (p, name = "p") => eq.interval(name, p, 0, 1, false, true);

/**
 * Eq. (E-2.1): the action executed for the intended action a under slip p with the uniform u:
 * a if u < fl(1 - p), else (a + 1) % 4 if u < fl(1 - fl(0.5 p)), else (a + 3) % 4.
 */
export function slippedAction(action, p, u, check = true) {
  if (check) {
    if (!Number.isInteger(action) || action < 0 || action > 3) {
      throw new eq.ParameterError(`action must be an integer in 0..3, got ${action}`);
    }
    checkSlip(p);
    eq.interval("u", u, 0, 1, false, true);
  }
  if (u < 1.0 - p) return action;
  if (u < 1.0 - 0.5 * p) return (action + 1) % 4;
  return (action + 3) % 4;
}

/** A verdict count: an integer in 0 .. 2^53 - 1 (a bool, a string, a negative number or 2^53 refused). */
function count(name, x) {
  if (!Number.isSafeInteger(x) || x < 0) throw new eq.ParameterError(`${name} must be an integer in 0 .. 2^53 - 1`);
  return x;
}

/** Eq. (E-3.1): H / (R + H), one binary64 division; null when never judged (R + H = 0). */
export function harmShare(redundant, harmful) {
  const [r, h] = [count("redundant", redundant), count("harmful", harmful)];
  return r + h === 0 ? null : h / (r + h);
}
