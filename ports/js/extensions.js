// Extension E-1 (spec/extensions.md): the judgement against a goal table Q_F, and the two
// rejected candidates kept beside it. Off unless a trial names it in `extensions`.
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
